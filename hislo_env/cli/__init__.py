"""cli stage of hislo_env."""
