"""Rosbag2Writer.write_many writes the bytes write does, message by message.

The recorder's writer thread hands each batch to ``write_many``; the bag must not depend on
how the messages were batched: log times out of order, chunks closed (at 1 MiB and by hand)
in the middle of a batch, single writes (the derived topics) in between.
"""

from __future__ import annotations

from pathlib import Path
import random

from rosbags.typesys import Stores, get_typestore

from fara_recorder.rosbag2_writer import Rosbag2Writer


def _bag(path: Path, batched: bool) -> bytes:
    typestore = get_typestore(Stores.ROS2_JAZZY)
    writer = Rosbag2Writer(path)
    writer.open()
    conns = [writer.add_connection(t, 'std_msgs/msg/String', typestore=typestore)
             for t in ('/a', '/b')]
    rng, sizes = random.Random(1), random.Random(2)
    batch: list = []
    for i in range(30000):
        log_ns = 10**18 + 1000 * i + rng.randint(-5000, 5000)
        entry = (rng.choice(conns), log_ns, rng.randbytes(rng.randint(8, 120)),
                 log_ns if i % 3 else 5 * i)
        if batched:
            batch.append(entry)
            if len(batch) >= sizes.randint(1, 900):
                writer.write_many(batch)
                batch = []
        else:
            writer.write(*entry)
        if i in (7000, 20000):
            writer.write_many(batch)
            batch = []
            writer.write(conns[0], log_ns, b'single', log_ns)
            if i == 20000:
                writer.storage.close_chunk()
    writer.write_many(batch)
    writer.close()
    return (path / f'{path.name}.mcap').read_bytes() + (path / 'metadata.yaml').read_bytes()


def test_batches_write_the_same_bag(tmp_path: Path) -> None:
    (tmp_path / 'one').mkdir()
    (tmp_path / 'many').mkdir()
    one = _bag(tmp_path / 'one' / 'bag', batched=False)
    many = _bag(tmp_path / 'many' / 'bag', batched=True)
    assert len(one) > 2**21  # several chunks of 1 MiB
    assert one == many
