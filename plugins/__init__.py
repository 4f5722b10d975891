"""fapf's built-in plugins, installed as `fapf_plugins` and registered through `fapf` entry points."""
