"""Study runner: study files expanded into trials, run on executors, stored as Parquet."""
