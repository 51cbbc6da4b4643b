//! The experiment runner: configs, the bbrl command-line tool, run directories, reports.
