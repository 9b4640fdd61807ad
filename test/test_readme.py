"""README.md and docs/ describe the project as it is: a README a newcomer reads to the end,
links that lead somewhere, no development history, every command and executable named."""

from __future__ import annotations

from pathlib import Path
import re

import pytest

from fara_bringup.cli import COMMANDS
from fara_studies.studies import STUDIES

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / 'README.md'
DOCS = sorted((ROOT / 'docs').glob('*.md'))
WRITTEN_ELSEWHERE = {'docs/architecture.md', 'docs/tuning.md'}
"""Pages others write (the architecture; the tuning study's): linked before they land."""
HISTORY = re.compile(r'\bissue \d+|\bthis round\b|\bbefore this\b|'
                     r'\b(?=[0-9a-f]*\d)(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b', re.IGNORECASE)
"""Issue numbers, "this round", commit hashes (7+ hex digits with a digit and a letter)."""


def test_the_readme_is_short_enough_to_read_to_the_end() -> None:
    assert len(README.read_text().splitlines()) <= 250


@pytest.mark.parametrize('page', [README, *DOCS], ids=lambda p: p.name)
def test_no_development_history(page: Path) -> None:
    found = [m.group(0) for m in HISTORY.finditer(page.read_text())]
    assert not found, f'{page.name}: {found}'


@pytest.mark.parametrize('page', [README, *DOCS], ids=lambda p: p.name)
def test_every_relative_link_leads_to_a_file(page: Path) -> None:
    for target in re.findall(r'\]\(([^)#\s]+)', page.read_text()):
        if re.match(r'[a-z]+:', target):
            continue  # a URL
        path = (page.parent / target).resolve()
        rel = path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else target
        assert path.exists() or rel in WRITTEN_ELSEWHERE, f'{page.name}: {target}'


def test_the_readme_names_every_command_study_and_executable() -> None:
    text = README.read_text()
    for command in COMMANDS:
        assert f'`fara {command}' in text, command
    for study in STUDIES:
        assert f'`{study}`' in text or f'study {study}' in text, study
    scripts = set()
    for setup in (ROOT / 'src').glob('*/setup.py'):
        scripts |= set(re.findall(r"'(\w+) = [\w.]+:\w+'", setup.read_text()))
    for exe in scripts - {'fara'}:
        assert f'`{exe}`' in text, exe
    packages = sorted(p.parent.name for p in (ROOT / 'src').glob('*/package.xml'))
    assert len(packages) == 8 and 'eight packages' in text
    for package in packages:
        assert f'| `{package}` |' in text, package
