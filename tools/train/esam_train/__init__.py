"""Training of small ESAM-family models on `esam synth` scenes (tools/train/train.py), built on the reference
modules of tools/reference/esam_ref."""
