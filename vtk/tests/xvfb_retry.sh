#!/usr/bin/env bash
# xvfb_retry.sh COMMAND...: runs COMMAND under `xvfb-run -a`, once more
# when it fails: with several Xvfb servers starting at once on a shared
# machine, a window now and then loses its display ("bad X server
# connection"). A real failure fails both times.
status=0
for attempt in 1 2; do
  xvfb-run -a "$@" && exit 0
  status=$?
  echo "xvfb_retry.sh: attempt $attempt exited with $status" >&2
done
exit $status
