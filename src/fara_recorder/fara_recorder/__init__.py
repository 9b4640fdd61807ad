"""``fara_recorder``: records the suite's topics into a rosbag2 bag (MCAP storage), beside the
simulation or a real robot.

Its parts: its parameters (:mod:`.config`), its subscriptions and what they see on the graph
(:mod:`.subscriptions`), the bag they feed (:mod:`.sink`, written by :mod:`.rosbag2_writer`),
and the topics derived for viewers (:mod:`.derived_topics`, :mod:`.tf`). The node itself is
:mod:`fara_recorder.nodes.recorder_node`."""
