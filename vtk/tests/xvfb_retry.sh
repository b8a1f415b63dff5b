#!/usr/bin/env bash
# xvfb_retry.sh COMMAND...: runs COMMAND under `xvfb-run -a`, up to twice
# more when it fails: with several Xvfb servers starting at once on a shared
# machine, a window now and then loses its display ("bad X server
# connection"). Each attempt starts looking for a free display at a random
# number, not at xvfb-run's 99, which every other run tries first. A real
# failure fails every time.
status=0
for attempt in 1 2 3; do
  xvfb-run -n $((100 + RANDOM % 800)) -a "$@" && exit 0
  status=$?
  echo "xvfb_retry.sh: attempt $attempt exited with $status" >&2
done
exit $status
