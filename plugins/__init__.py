"""fapf's built-in plugins, installed as `fapf_plugins`, registered through `fapf` entry points."""
