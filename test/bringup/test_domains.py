"""Domain leases: two holders never share an id, and a dead holder frees its id."""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

import pytest

from fara_bringup import domains


@pytest.fixture(autouse=True)
def own_lock_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv('FARA_DOMAIN_LOCK_DIR', str(tmp_path))


def test_leases_are_exclusive_and_released() -> None:
    held = [domains.lease_domain() for _ in range(5)]
    ids = [lease.domain_id for lease in held]
    assert len(set(ids)) == 5 and set(ids) <= set(domains.USABLE_DOMAIN_IDS)
    assert domains.try_lease(ids[0]) is None
    held[0].release()
    again = domains.try_lease(ids[0])
    assert again is not None
    again.release()
    for lease in held[1:]:
        lease.release()


def test_another_process_cannot_take_a_held_id_until_it_exits() -> None:
    lease = domains.lease_domain()
    probe = ('from fara_bringup import domains; '
             f'print(domains.try_lease({lease.domain_id}) is None)')
    out = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                         timeout=60)
    assert out.stdout.strip() == 'True', out.stderr
    lease.release()
    out = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                         timeout=60)
    assert out.stdout.strip() == 'False', out.stderr


def test_all_ids_held_is_a_clear_error() -> None:
    held = [domains.try_lease(i) for i in domains.USABLE_DOMAIN_IDS]
    try:
        with pytest.raises(domains.BringupError, match='no free ROS domain id'):
            domains.lease_domain()
    finally:
        for lease in held:
            if lease is not None:
                lease.release()
