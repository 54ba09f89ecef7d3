"""The thesis's devices over serial: parsers, reader, recorder, emulators and a live view.

The belt carried a Honeywell HMR3300 compass and a Hitachi H48C accelerometer (behind a
microcontroller), both on serial links; the program read them at 20 Hz and drew the walker
(thesis ch. 6.1, Fig 6.1.3 and 6.3.5). Here:

    HMR3300 ─ serial ─► DevicePort (thread, HMR3300Parser) ─┐
                                                            ├─► RowMerger ─► RecordingWriter (CSV + sidecar)
    H48C ── serial ──► DevicePort (thread, H48CParser) ─────┘        └──────► live view (Tracker)

* :mod:`.hmr3300`, :mod:`.h48c` — the line protocols, parsed (never raising, drops counted) and
  produced; :mod:`.lines` — the carry-over buffer that turns reads into lines;
* :mod:`.reader` — a thread per port (any pyserial name or URL), reconnecting; rows paced by the
  accelerometer on the host's monotonic clock, the compass held;
* :mod:`.recorder` — sessions and a writer whose file is valid at every moment;
* :mod:`.emulator` — both devices on pseudo-terminals, replaying a recording, faults on demand;
* :mod:`.live` — the track, step marks and heading drawn as they grow (notebook, window, terminal).

Units: s, m/s² (body frame x forward, y left, z up), degrees (heading clockwise from magnetic
north), µT. Protocol details and wiring: ``docs/devices.md``.
"""
