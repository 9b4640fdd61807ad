"""The API documentation: every package builds with rosdoc2 without a warning (scripts/docs),
and the pages show what the docstrings say (equations as literal blocks, links across
packages)."""

from __future__ import annotations

import importlib.util
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = tuple(sorted(p.parent.name for p in (ROOT / 'src').glob('*/package.xml')))


def _builder():
    spec = importlib.util.spec_from_file_location('build_docs', ROOT / 'scripts' / 'build_docs.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_package_uses_the_one_doc_conf() -> None:
    confs = {p: (ROOT / 'src' / p / 'doc' / 'conf.py').read_text() for p in PACKAGES}
    assert len(set(confs.values())) == 1, 'the doc/conf.py files differ: copy fara_common\'s'
    assert set(_builder().PACKAGES) == set(PACKAGES)


@pytest.mark.slow
def test_api_docs_build_without_a_warning(tmp_path: Path) -> None:
    out = tmp_path / 'docs'
    proc = subprocess.run([str(ROOT / 'scripts' / 'docs'), '--out', str(out)],
                          capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr[-3000:]
    for p in PACKAGES:
        assert (out / p / 'index.html').is_file()
        assert f'href="{p}/index.html"' in (out / 'index.html').read_text()
    page = (out / 'fara_controller' / 'fara_controller.laws.proposed.html').read_text()
    # the equations are a literal block (their columns kept), not a paragraph or a quote
    pre = page[page.index('<pre>'):page.index('</pre>')]
    assert 'kappa1^(-1/rho1) sig(Y)^(1/rho1)' in pre and '(eq 13, rad)' in pre
    # |Y| is text, not a substitution; a type alias is shown by its name
    assert '|Y|' in page.replace('&#124;', '|')
    assert 'TypeAliasForwardRef' not in page and 'Alias for field number' not in page
    for html in out.glob('*/*.html'):  # no escape of |x| shows, even in a literal
        assert '\\|' not in html.read_text().replace('\\n', ''), html.name
    # intersphinx: fara_controller links into fara_common's pages
    config = (out / 'fara_controller' / 'fara_controller.config.html').read_text()
    assert 'href="../fara_common/fara_common.' in config
    assert (out / '.fara-docs').is_file()


@pytest.mark.slow
def test_a_docstring_warning_fails_the_build(tmp_path: Path) -> None:
    pkg = tmp_path / 'src' / 'demo_docs'
    (pkg / 'demo_docs').mkdir(parents=True)
    (pkg / 'resource').mkdir()
    (pkg / 'resource' / 'demo_docs').write_text('')
    (pkg / 'package.xml').write_text(
        '<?xml version="1.0"?>\n<package format="3"><name>demo_docs</name><version>0.0.1'
        '</version><description>demo</description><maintainer email="a@b.invalid">a'
        '</maintainer><license>Apache-2.0</license><export><build_type>ament_python'
        '</build_type></export></package>\n')
    (pkg / 'setup.py').write_text('from setuptools import setup\nsetup(name="demo_docs")\n')
    bad = '"""A docstring with ``an unclosed literal."""\n'
    (pkg / 'demo_docs' / '__init__.py').write_text(bad)
    (tmp_path / 'work').mkdir()
    (tmp_path / 'xref').mkdir()
    name, warnings, code = _builder().build_package(pkg, tmp_path / 'out', tmp_path / 'work',
                                                   tmp_path / 'xref')
    assert name == 'demo_docs'
    assert any('Inline literal start-string without end-string' in w for w in warnings), warnings


def test_docs_refuses_to_replace_a_directory_it_did_not_make(tmp_path: Path) -> None:
    mine = tmp_path / 'docs'
    mine.mkdir()
    (mine / 'notes.txt').write_text('keep me')
    proc = subprocess.run([sys.executable, str(ROOT / 'scripts' / 'build_docs.py'),
                           '--out', str(mine)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.count('\n') == 1 and 'not an output of scripts/docs' in proc.stderr
    assert (mine / 'notes.txt').read_text() == 'keep me'
