"""TAMP strategies (IDTMP, ...), each registered by name through the plugin hooks."""
