"""Re-make the report body and figures of a finished ``fara study tuning`` from its
results.json (no run is repeated): for working on the report, or reading a study run
elsewhere.

    .venv/bin/python bench/tuning_rerender.py DIR/results.json NEW_DIR

writes NEW_DIR/report.md (the study's body, without the header of the original run) and
NEW_DIR/figures/*.png. NEW_DIR must not exist. A results.json written before the study had
seeds is read as one seed (replicate 0) with its own number of held-out samples.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys

from fara_studies.tuning.levels import DEFAULT_CAP_NM
from fara_studies.tuning.plan import Plan
from fara_studies.tuning.report import report


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('results')
    p.add_argument('out')
    args = p.parse_args()
    data = json.loads(Path(args.results).read_text())
    if data.get('study') != 'tuning' or data.get('partial', True):
        print(f'{args.results}: not a complete fara study tuning output', file=sys.stderr)
        return 2
    out = Path(args.out)
    if out.exists():
        print(f'{out}: exists', file=sys.stderr)
        return 2
    runs = data['runs']
    laws = tuple(dict.fromkeys(r['controller'] for r in runs))
    conditions = tuple(dict.fromkeys(r['condition'] for r in runs))
    ns = argparse.Namespace(laws=laws, conditions=conditions, budget=data['budget'],
                            batch=data['batch'], holdout=data['holdout'],
                            holdout_points=data['holdout_points'], seed=data['seed'],
                            duration=runs[0]['duration_s'], config_dir=None,
                            seeds=data.get('seeds', 1),
                            chattering_cap=data.get('chattering_cap_nm', DEFAULT_CAP_NM))
    out.mkdir(parents=True)
    body = report(runs, Plan.of(ns), out / 'figures')
    (out / 'report.md').write_text(body + '\n', encoding='utf-8')
    print(f'wrote {out / "report.md"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
