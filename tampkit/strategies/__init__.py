"""TAMP strategies (IDTMP, ...), each registered by name through the plugin hooks; IDTMP's learning
policy (idtmp_learning, scene_facts) lives beside it."""
