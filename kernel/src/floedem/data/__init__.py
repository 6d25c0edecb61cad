"""Files: netCDF and CSV written atomically with checksums and read with checks (``io``), and
the registry of every netCDF variable (``variables``). Imports only :mod:`floedem.core`."""
