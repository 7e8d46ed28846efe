"""Parameter files of hislo_env, installed as the package data `hislo_env.configs`.

Every YAML value carries its source in a comment or a `source` field; the typed
schema that validates them is `hislo_env.config.schema`.
"""
