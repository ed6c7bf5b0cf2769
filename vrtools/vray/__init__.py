"""V-Ray scene semantics shared by every feature: one module per V-Ray concept, decoded in one place.

Between ``schema`` and the feature packages (convert, lint, render, assets): each module here turns
a part of a parsed scene into what the features work with, so the features never decode it
themselves.
"""
