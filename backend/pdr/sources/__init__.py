"""Sources: live boards, recordings and replays behind one interface (architecture: Sources).

:mod:`.base` the event types and the :class:`~.base.Source` protocol; :mod:`.recording`
a recording as a source (no clock); :mod:`.replay` a recording with a clock (speed, pause,
resume, seek, loop); :mod:`.live` a device session as a source; :mod:`.track` a consumer
that runs the pipeline on any source, identically whatever its kind.

This ``__init__`` imports only :mod:`.base`, so the iNEMO layer can use the event types.
"""

from .base import (
    EndOfStream,
    Problem,
    Rewind,
    SampleBatch,
    Source,
    SourceError,
    SourceEvent,
    SourceInfo,
)

__all__ = ["EndOfStream", "Problem", "Rewind", "SampleBatch", "Source", "SourceError",
           "SourceEvent", "SourceInfo"]
