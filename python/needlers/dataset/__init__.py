"""Simulated insertion datasets: schema, shards, manifest, reading, splitting and checks (made by
:func:`needlers.generation.generate`).

A dataset is a folder with one Parquet shard per trajectory (``shard-00042.parquet``) and a
``_manifest.json`` recording the configuration, the column table, shard checksums and failures. The
columns are documented in :mod:`needlers.dataset.schema`.
"""

from needlers.dataset.info import column_summary, info, validate
from needlers.dataset.manifest import load_manifest
from needlers.dataset.randomisation import Randomisation
from needlers.dataset.read import read_dataset
from needlers.dataset.schema import COLUMNS, INPUT_COLUMNS, OUTPUT_COLUMNS, SCHEMA_VERSION
from needlers.dataset.split import split_rows

__all__ = [
    "COLUMNS",
    "INPUT_COLUMNS",
    "OUTPUT_COLUMNS",
    "SCHEMA_VERSION",
    "Randomisation",
    "column_summary",
    "info",
    "load_manifest",
    "read_dataset",
    "split_rows",
    "validate",
]
