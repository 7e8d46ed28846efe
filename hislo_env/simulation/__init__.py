"""simulation stage of hislo_env."""
