"""What every ``fara`` command shares, with no ROS import: argument types, output files written
whole or not at all, SIGINT/SIGTERM outside a ROS run, progress lines. Used by ``fara``
(fara_bringup), ``fara_analyze`` (fara_analysis) and the studies (fara_studies)."""
