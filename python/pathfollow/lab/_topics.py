"""The topics of the lab loop's own channels in a log (JSON messages); below the loop
(:mod:`pathfollow.lab._run`) and the live view (:mod:`pathfollow.lab.live`), which both use them."""

#: Topics of the lab loop's own channels in the log (JSON).
WATCHDOG_TOPIC = "/lab/watchdog"
TIMING_TOPIC = "/lab/timing"
