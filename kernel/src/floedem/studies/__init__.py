"""Studies beyond the paper's programme, one module each."""
