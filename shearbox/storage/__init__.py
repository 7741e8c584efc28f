"""The run folder on disk: its layout and records (runfolder), reading a folder's raw
output back into tables (readers), and the file locks that let several processes share it
(locks)."""
