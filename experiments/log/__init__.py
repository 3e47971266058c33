"""The sweep log: the one MCAP writer and the one reader of robowing (this module is their façade).

A sweep file holds every run of a protocol: its commanded kinematics, raw gauge voltages,
calibrated and true wrenches, flags and stroke-averaged results, with the protocol, every
parameter, the seeds and the software version as file metadata. ``docs/log_format.md`` is the
user's description of the layout; this docstring is the implementer's. The code lives in one
module per concept: ``log.schemas`` (the protobuf messages and their wire format),
``log.layout`` (what writer and reader agree on: names, encodings, ``LogError``),
``log.display`` (which samples the viewer copies keep),
``log.writer`` (``SweepWriter``, ``write_sweep``) and ``log.reader`` (``read_sweep``,
``read_run``). Import from here.

Layout (one MCAP file, zstd chunks, chunk and message indexes, CRCs on everything)
-------------------------------------------------------------------------------------
* Schemas: three protobuf messages, built here at run time as one ``FileDescriptorSet`` (no
  protoc step) and registered with encoding ``"protobuf"``, which Foxglove and rerun both
  decode: ``robowing.log.ArrayBatch`` (a batch of rows of one array channel),
  ``robowing.log.AxisSample`` and ``robowing.log.Vector3Sample`` (one sample of a roll/pitch/yaw
  or x/y/z vector, for viewers).
* Metadata ``robowing.sweep`` (first record after the schemas): protocol, parameters, seed,
  run ids, software versions.
* Per run, in protocol order, with **per-run topics** ``/<run_id>/<channel>`` so every run keeps
  its own simulated time from 0 (``log_time`` = ``publish_time`` = simulated time in ns): its
  channel records; the chunks of its array channels (``ArrayBatch``; the time base is the
  float64 channel ``t_s``); the chunks of its viewer channels (``/<run_id>/plot/...``, one
  sample message per kept sample: :data:`PLOT_CHANNELS`, :data:`PLOT_MEANS`); and last a metadata
  record ``robowing.run/<run_id>`` (condition, summary, seed, channel list). That record closes
  the run. Both metadata records end in a ``crc32`` entry (``log.layout.CRC_KEY``); a run's
  covers its channel records and its closing entries, so with the chunks' own CRCs a run counts
  as recovered from a damaged file only if every byte it is rebuilt from is intact.
* Summary section as the MCAP spec has it (schemas, channels, statistics, chunk and metadata
  indexes, summary offsets) and the footer.

The reader makes one linear pass over the records, as the ``mcap`` package's ``NonSeekingReader``
does, checking the data-section, chunk, metadata-record and summary CRCs; it parses only the records it needs
(with the package's record classes) and decompresses only the chunks of the runs and channels
asked for, so the same code reads a healthy file and salvages a damaged one.

Precision. Array channels are stored as float32 when they are float64 in the record, except the
names in :data:`FLOAT64_CHANNELS`: the time base, kept exactly as computed so that log times,
measured-stroke boundaries and a re-run's times agree to the nanosecond (float32 would round a
20 s time to 2 µs). float32's 24 bits exceed the sensor's resolution (1/32 N·mm in 250 N·mm,
13 bits) and the ADC's 16 bits, and its rounding moves a stroke average by ~1e-7 of the peak.
The stroke-averaged results themselves live in the run's summary (JSON, full float64
precision). Other dtypes (bool, integers) are stored as they are. The reader returns each array
in its stored dtype; the viewer channels carry the stored float32 values, scaled, as doubles.

Format 2 (``robowing-sweep/2``; format 1 files read as before). Batches are packed
(``log.schemas.pack_values``: column by column, optionally delta-coded, byte planes; the
smaller of the two once compressed, chosen per batch); the gauge voltages are stored as the
ADC's integer codes with their quantum, and the calibrated sensor wrench is not stored but
recomputed on read from them, its bias and calibration matrix (``RunRecord.encodings``, used by
the writer only where it gives back the float32 value bit for bit); the stroke means' viewer
lines are their two ends. The reader returns exactly what format 1 returned.

Format 3 (``robowing-sweep/3``; formats 1 and 2 read as before). The packings include the
second and third differences, chosen per batch by the bits their values need
(``log.schemas.pack_smallest``); the pair wrenches are stored as the difference of their float32
bits from the sum of their logged terms (``{"sum_of": ...}`` in ``RunRecord.encodings``, exact);
the viewer copies hold the samples a plot's line needs to stay within 0.5 % of the channel's
range (``log.display``; ``viewer_rate`` in the sweep's metadata, ``"full"`` keeps every
sample). The reader returns exactly what format 2 returned.

Speed. The paper's sweep holds ~5·10⁵ viewer samples. The per-message MCAP records and the
protobuf wire format of the messages are written here with numpy, whole arrays at a time, and the
``mcap`` package's record classes write every other record; ``mcap.writer.Writer.add_message``
costs ~4 µs a message, ~2 s for those samples alone. The tests parse what is written with the official protobuf
runtime, the ``mcap`` package's own readers and rerun's MCAP loader.
"""

from __future__ import annotations

from robowing.experiments.log.layout import (
    FLOAT64_CHANNELS, FORMAT, MAX_CHANNEL_ID, MEASURED_CHANNEL, PLOT_CHANNELS, PLOT_MEANS, RUN_METADATA, LogError, run_channel_count,
    software_versions, to_json,
)  # fmt: skip
from robowing.experiments.log.reader import Sweep, as_recorded, read_run, read_sweep, recovered_name
from robowing.experiments.log.schemas import ARRAY_BATCH, AXIS_SAMPLE, VECTOR_SAMPLE, file_descriptor_set
from robowing.experiments.log.writer import PartMismatch, SweepWriter, write_sweep

__all__ = [
    "FORMAT",
    "FLOAT64_CHANNELS",
    "PLOT_CHANNELS",
    "ARRAY_BATCH",
    "AXIS_SAMPLE",
    "VECTOR_SAMPLE",
    "PLOT_MEANS",
    "MEASURED_CHANNEL",
    "RUN_METADATA",
    "MAX_CHANNEL_ID",
    "run_channel_count",
    "LogError",
    "Sweep",
    "SweepWriter",
    "PartMismatch",
    "write_sweep",
    "read_sweep",
    "read_run",
    "as_recorded",
    "recovered_name",
    "file_descriptor_set",
    "software_versions",
    "to_json",
]
