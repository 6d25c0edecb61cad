"""Speed: the kernel benchmark (``kernel``), the implicit scheme's (``implicit``), the LIGGGHTS
adapter (``liggghts``) and floedem beside LIGGGHTS (``vs_liggghts``)."""
