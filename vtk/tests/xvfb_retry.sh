#!/usr/bin/env bash
# xvfb_retry.sh COMMAND...: runs COMMAND under `xvfb-run -a`, up to twice
# more when it fails: with several Xvfb servers starting at once on a shared
# machine, a window now and then loses its display ("bad X server
# connection"). Each attempt starts looking for a free display at a random
# number, not at xvfb-run's 99, which every other run tries first; and the
# server does not reset when the last client leaves (-noreset): a test that
# closes one window and opens the next could reach the server mid-reset and
# lose its display (seen in a CI run: three attempts in a row aborted at a
# second window). A real failure fails every time; exit status 77 (a
# skipped test) is passed on at once.
status=0
for attempt in 1 2 3; do
  xvfb-run -n $((100 + RANDOM % 800)) -a -s "-screen 0 1280x1024x24 -noreset" "$@" && exit 0
  status=$?
  ((status == 77)) && exit 77  # skipped (no data): nothing to retry
  echo "xvfb_retry.sh: attempt $attempt exited with $status" >&2
done
exit $status
