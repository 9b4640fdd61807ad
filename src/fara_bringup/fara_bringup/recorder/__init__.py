"""``fara_recorder``'s parts: its parameters (:mod:`.config`), its subscriptions and what they
see on the graph (:mod:`.subscriptions`), and the bag they feed (:mod:`.sink`). The node itself
is :mod:`fara_bringup.nodes.recorder_node`."""
