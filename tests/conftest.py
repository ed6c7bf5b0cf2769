"""Shared test paths: the project's own fixtures and the read-only real-world corpus beside the repo."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FIXTURES = REPO / "fixtures"
VALID = FIXTURES / "scenes" / "valid"
INVALID = FIXTURES / "scenes" / "invalid"
CORPUS = REPO.parent / "shared" / "corpus"


def corpus_files(kind: str, pattern: str) -> list[Path]:
    root = CORPUS / kind
    return sorted(root.rglob(pattern)) if root.is_dir() else []


needs_corpus = pytest.mark.skipif(not (CORPUS / "vrscene").is_dir(), reason="../shared/corpus is absent")
