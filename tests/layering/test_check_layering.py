#!/usr/bin/env python3
"""check_layering.py on a synthetic tree: an include that climbs, a bare include of a header
beside the file and LibTorch in a layer without it are found; includes downward, of the own
layer by folder, of system headers and of generated headers pass."""
import os
import subprocess
import sys
import tempfile

checker = sys.argv[1]
with tempfile.TemporaryDirectory() as root:
    def write(path, text):
        os.makedirs(os.path.dirname(os.path.join(root, path)), exist_ok=True)
        open(os.path.join(root, path), 'w').write(text)
    write('CMakeLists.txt', 'set(METARL_LAYERS core envs agents)\nset(METARL_LAYERS_WITHOUT_LIBTORCH core envs)\n')
    write('core/files.h', '#pragma once\n#include <string>\n')
    write('core/files.cpp', '#include "core/files.h"\n#include "files.h"\n')
    write('envs/tiger/tiger.h', '#include "core/files.h"\n#include "agents/net.h"\n#include <torch/torch.h>\n')
    write('agents/net.h', '#include <torch/torch.h>\n#include "envs/tiger/tiger.h"\n#include "metarl_version.h"\n')
    run = subprocess.run([sys.executable, checker, root], capture_output=True, text=True)
    lines = run.stdout.strip().split('\n')
    expected = [
        'core/files.cpp:2: "files.h" is a header of this layer; name it by its folder ("core/files.h")',
        'envs/tiger/tiger.h:2: "agents/net.h" climbs from envs/ (layer 1) to agents/ (layer 2)',
        'envs/tiger/tiger.h:3: <torch/torch.h> in envs/, a layer without LibTorch',
    ]
    assert run.returncode == 1, run.stdout
    assert lines[:-1] == expected, lines
    assert lines[-1] == 'check_layering: 3 violations', lines[-1]
print('test_check_layering: ok')
