"""Rule files shipped with etkb: the paper's Tables 2-17 (``paper/tables.etr``) and errata."""
