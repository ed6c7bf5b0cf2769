"""vrtools.lint: the .vrscene linter (rules, config, suppressions, fixes, reporters, whole runs)."""

from .config import ConfigError, LintConfig
from .engine import LintResult, apply_fixes, lint_file, lint_scene, lint_text
from .rule import RULES, Finding, Fix, Rule, rule
from .run import FileDiff, FileRun, FixConflict, LintRun, Skipped, Unreadable, lint_paths

__all__ = ["ConfigError", "FileDiff", "FileRun", "Finding", "Fix", "FixConflict", "LintConfig", "LintResult",
           "LintRun", "RULES", "Rule", "Skipped", "Unreadable", "apply_fixes", "lint_file", "lint_paths", "lint_scene",
           "lint_text", "rule"]
