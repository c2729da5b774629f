"""ST iNEMO V2 board: serial protocol, stream parser, device session and emulator.

Everything here follows ``shared/reference/inemo-formats.md`` (cited as "formats §1" for
the serial frame protocol and "formats §2" for the iNEMO Suite GUI log file):

* :mod:`.protocol` frame layout, control bytes, message ids, NACK codes, commands and
  responses; :mod:`.output_mode` the 4-byte output mode; :mod:`.data` the sensor data
  frame payload for any sensor subset and the optional AHRS block;
* :mod:`.units` the one place converting board units to SI;
* :mod:`.parser` the incremental byte-stream parser (resynchronisation, lost frames);
* :mod:`.session` a device session over pyserial (errors, reconnection) and
  :mod:`.timestamps` the host time stamps of its frames;
* :mod:`.board` the emulated board's protocol state machine and :mod:`.emulator` the
  pseudo-terminal that serves it; :mod:`.cli` the ``pdr emulate`` command;
* :mod:`.recorder` the append-only GUI log writer for live sessions; :mod:`.logcolumns`
  the GUI log's column names and units, shared by the reader and the writers;
* :mod:`.bench` the parser throughput benchmark.

The package imports nothing from :mod:`pdr.formats` at import time, so the format reader
``pdr.formats.inemo_log`` can build on it.
"""
