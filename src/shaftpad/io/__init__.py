"""Files: the result schema, netCDF output and atomic writes."""
