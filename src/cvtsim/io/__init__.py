"""Files: vehicle and study files, logged runs, the built-in vehicles."""
