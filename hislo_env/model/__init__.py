"""model stage of hislo_env."""
