"""ambit-lab: a workbench for anticipatory, multimodal body recruitment on humanoids."""

__version__ = "0.1.0"
