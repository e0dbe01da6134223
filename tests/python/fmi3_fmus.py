"""Builds the FMI 3.0 test FMUs of cosim/tests/fmus/ (C models with known
answers, see fmi3_models.c; descriptions in fmus/fmi3/) the way
cosim/tests/support/fmi3_fmus.rs does: one `cc -shared` per model, zipped
with its description, the binary under FMI 3.0's platform folder.

    python tests/python/fmi3_fmus.py OUTDIR     # writes OUTDIR/<Model>.fmu
"""

import os
import platform
import sys

from me_fmus import SOURCES, compile_fmu

MODELS = ["Fmi3Decay", "Fmi3Oscillator", "Fmi3Ball", "Fmi3Stair", "Fmi3Arrays", "Fmi3Types"]


def build(name, out_dir):
    """OUT_DIR/<name>.fmu (binaries/x86_64-linux/<name>.so + modelDescription.xml)."""
    return compile_fmu(name, out_dir, os.path.join(SOURCES, "fmi3_models.c"), "MODEL_" + name[len("Fmi3"):].upper(),
                       os.path.join(SOURCES, "fmi3", name + ".xml"), f"binaries/{platform.machine()}-linux/{name}.so")


if __name__ == "__main__":
    for model in MODELS:
        print(build(model, sys.argv[1]))
