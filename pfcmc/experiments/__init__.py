"""The paper's experiments: its calibration and validation tables against the laboratory (paper) and
the 3D-vs-2D contact-network experiment of its section 2 (section2)."""
