"""Build the API documentation of every package with rosdoc2, as docs.ros.org does.

    scripts/docs [--out DIR] [PACKAGE ...]

rosdoc2 (``rosdoc2 build -p src/<package>``) runs sphinx-apidoc and Sphinx with autodoc on each
ament_python package, with the package's ``doc/conf.py`` and, through intersphinx, links to the
packages built before it. The packages are built in dependency order (independent ones two at a
time); DIR/index.html lists them. Any Sphinx or rosdoc2 warning fails the build (exit 1, the
warnings on stderr), as ``sphinx-build -W`` would; a usage error exits 2 with one line.

DIR (default build/docs) must not exist, or must be the output of an earlier run of this
script (it holds the file .fara-docs), which is then replaced; nothing else is overwritten.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ThreadPoolExecutor
import html
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

ROOT = Path(__file__).resolve().parent.parent


def _stages() -> tuple[tuple[str, ...], ...]:
    """The packages of ``src/`` in dependency order (from their package.xml): each stage
    depends only on the stages before it."""
    deps = {}
    for xml in sorted(ROOT.glob('src/*/package.xml')):
        root = ET.parse(xml).getroot()
        deps[xml.parent.name] = {e.text.strip() for tag in ('depend', 'exec_depend')
                                 for e in root.iter(tag) if e.text}
    stages: list[tuple[str, ...]] = []
    done: set[str] = set()
    while len(done) < len(deps):
        ready = tuple(sorted(p for p, d in deps.items()
                             if p not in done and not (d & deps.keys()) - done))
        if not ready:
            raise SystemExit(f'scripts/docs: the packages depend on each other in a circle: '
                             f'{sorted(deps.keys() - done)}')
        stages.append(ready)
        done.update(ready)
    return tuple(stages)


STAGES = _stages()
PACKAGES = tuple(p for stage in STAGES for p in stage)
MARKER = '.fara-docs'
WARNING = re.compile(r'\b(WARNING|ERROR|CRITICAL|SEVERE)\b')


class DocsError(Exception):
    """A usage error: one line, exit 2."""


def _bin(name: str) -> str:
    here = Path(sys.executable).with_name(name)
    return str(here) if here.exists() else name


def _description(package: str) -> str:
    root = ET.parse(ROOT / 'src' / package / 'package.xml').getroot()
    return ' '.join((root.findtext('description') or '').split())


def build_package(package_dir: Path, out: Path, work: Path,
                  xref: Path) -> tuple[str, list[str], int]:
    """rosdoc2 on the package in ``package_dir``; returns (its name, the warning lines, the
    return code). Its log is ``work/<name>.log``."""
    package = package_dir.name
    env = dict(os.environ)
    env['PATH'] = f'{Path(sys.executable).parent}{os.pathsep}{env.get("PATH", "")}'
    env.setdefault('ROS_LOG_DIR', str(work / 'ros-log'))
    proc = subprocess.run(
        [_bin('rosdoc2'), 'build', '-p', str(package_dir), '-o', str(out),
         '-d', str(work / package), '-c', str(xref), '-u', '..'],
        cwd=work, env=env, capture_output=True, text=True, check=False)
    text = proc.stdout + proc.stderr
    (work / f'{package}.log').write_text(text, encoding='utf-8')
    warnings = [line.strip() for line in text.splitlines()
                if WARNING.search(line) and '[INFO]' not in line]
    if proc.returncode and not warnings:
        warnings = text.strip().splitlines()[-3:]
    return package, warnings, proc.returncode


def _index(out: Path, packages: list[str]) -> None:
    rows = '\n'.join(
        f'<li><a href="{p}/index.html"><code>{p}</code></a>: {html.escape(_description(p))}</li>'
        for p in packages)
    (out / 'index.html').write_text(
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        '<title>fara-fxsmc API documentation</title>'
        '<style>body{font-family:sans-serif;max-width:50em;margin:2em auto;padding:0 1em;'
        'line-height:1.5;color:#222}li{margin:.6em 0}code{font-size:1.05em}</style></head><body>'
        '<h1>fara-fxsmc: API documentation</h1>'
        '<p>One page set per ROS 2 package, built with rosdoc2 (as docs.ros.org builds ROS '
        'packages) from the docstrings: each algorithm module states its equations and every '
        'deviation from the printed paper. The user documentation is README.md and docs/ in '
        'the repository.</p>'
        f'<ul>\n{rows}\n</ul></body></html>\n', encoding='utf-8')


def build(out: Path, packages: list[str], jobs: int = 2) -> list[str]:
    """Build ``packages`` into ``out``; returns the warnings (empty: success)."""
    if out.exists() and not (out / MARKER).is_file():
        raise DocsError(f'{out} exists and is not an output of scripts/docs; not replacing it')
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f'.{out.name}.partial-', dir=out.parent))
    work = Path(tempfile.mkdtemp(prefix='fara-docs-'))
    warnings: list[str] = []
    try:
        xref = work / 'xref'
        xref.mkdir()
        for stage in STAGES:
            todo = [p for p in stage if p in packages]
            # each build of a stage reads its own copy of the inventories of the stages before
            copies = []
            for p in todo:
                mine = work / f'xref-{p}'
                shutil.copytree(xref, mine)
                copies.append(mine)
            with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
                results = list(pool.map(
                    lambda a: build_package(ROOT / 'src' / a[0], staging, work, a[1]),
                    zip(todo, copies)))
            for (package, found, code), mine in zip(results, copies):
                warnings += [f'{package}: {w}' for w in found]
                if code:
                    warnings.append(f'{package}: rosdoc2 exited with status {code} '
                                    f'(log: {work / (package + ".log")})')
                if (mine / package).is_dir():
                    shutil.copytree(mine / package, xref / package, dirs_exist_ok=True)
        if warnings:
            return warnings
        _index(staging, [p for p in PACKAGES if p in packages])
        (staging / MARKER).write_text('made by scripts/docs\n', encoding='utf-8')
        mode = 0o777 & ~_umask()
        os.chmod(staging, mode)
        if out.exists():
            old = out.with_name(f'.{out.name}.old-{os.getpid()}')
            out.rename(old)
            staging.rename(out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            staging.rename(out)
        return []
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
        if not warnings:
            shutil.rmtree(work, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog='scripts/docs',
        description='Build the API documentation of the packages with rosdoc2 (warnings are '
        'errors) into DIR/<package>/index.html and DIR/index.html.')
    parser.add_argument('--out', default=str(ROOT / 'build' / 'docs'), metavar='DIR',
                        help='output directory (default: build/docs in the repository)')
    parser.add_argument('--jobs', type=int, default=2, metavar='N',
                        help='packages built at once within a dependency stage (default 2)')
    parser.add_argument('packages', nargs='*', metavar='PACKAGE',
                        help=f'packages to build (default: all: {", ".join(PACKAGES)})')
    args = parser.parse_args(argv)
    packages = list(args.packages or PACKAGES)
    unknown = [p for p in packages if p not in PACKAGES]
    if unknown:
        parser.error(f'unknown package {unknown[0]!r}; choose from {", ".join(PACKAGES)}')
    out = Path(args.out)
    start = time.monotonic()
    try:
        warnings = build(out, packages, args.jobs)
    except (DocsError, OSError) as exc:
        print(f'scripts/docs: error: {exc}', file=sys.stderr)
        return 2
    if warnings:
        for w in warnings:
            print(f'scripts/docs: {w}', file=sys.stderr)
        print(f'scripts/docs: {len(warnings)} warnings: nothing written', file=sys.stderr)
        return 1
    print(f'scripts/docs: {len(packages)} packages in {time.monotonic() - start:.0f} s: '
          f'{out / "index.html"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
