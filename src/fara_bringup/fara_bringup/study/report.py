"""Write a study's outputs: DIR/report.md, DIR/results.json, DIR/figures/*.png."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from datetime import UTC, datetime
import json
from pathlib import Path
import platform
from typing import Any

from fara_bringup.study.common import Record, Study
from fara_common.errors import DomainError


def write(study: Study, records: Sequence[Record], args: argparse.Namespace, out: Path,
          command: str, wall_s: float, where: str) -> Path:
    """Write the three outputs into ``out``; returns the report's path."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        body = study.report(records, args, out / 'figures')
        results: dict[str, Any] = {
            'study': study.name, 'command': command, 'runs': list(records),
            'wall_time_s': wall_s, 'where': where,
        }
        (out / 'results.json').write_text(json.dumps(results, indent=1) + '\n', encoding='utf-8')
        header = [
            f'# fara study {study.name}',
            '',
            f'`{command}`',
            '',
            f'{len(records)} runs of {args.duration:g} s simulated each, {where}; '
            f'{wall_s:.1f} s wall on {platform.node()} '
            f"({datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')}). Control period 1 ms unless "
            'a run says otherwise; RMSE (eq 31) over [2 s, end]; chattering = mean |tau_k - '
            'tau_(k-1)| over the same window (N m per step). Every run, its settings and its '
            'metrics are in results.json.',
            '',
            '',
        ]
        path = out / 'report.md'
        path.write_text('\n'.join(header) + body + '\n', encoding='utf-8')
    except OSError as exc:
        raise DomainError(f'cannot write {out}: {exc}') from exc
    return path
