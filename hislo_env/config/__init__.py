"""config stage of hislo_env."""
