"""vrtools.lint: the .vrscene linter (rules, config, suppressions, fixes, reporters)."""

from .config import ConfigError, LintConfig
from .engine import LintResult, apply_fixes, lint_file, lint_scene, lint_text
from .rule import RULES, Finding, Fix, Rule, rule

__all__ = ["ConfigError", "Finding", "Fix", "LintConfig", "LintResult", "RULES", "Rule", "apply_fixes",
           "lint_file", "lint_scene", "lint_text", "rule"]
