"""Pedestrian data sets: the ETH/UCY loader (``frame pedestrian_id x y`` text files)."""

from probavoid.data.ethucy import (
    DATA_ENV,
    DEFAULT_DT,
    DEFAULT_FRAME_STEP,
    SECONDS_PER_FRAME,
    DataError,
    Recording,
    Track,
    default_data_dir,
    default_data_files,
    load_ethucy,
    resolve_data_file,
)

__all__ = [
    "DATA_ENV",
    "DEFAULT_DT",
    "DEFAULT_FRAME_STEP",
    "SECONDS_PER_FRAME",
    "DataError",
    "Recording",
    "Track",
    "default_data_dir",
    "default_data_files",
    "load_ethucy",
    "resolve_data_file",
]
