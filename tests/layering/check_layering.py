#!/usr/bin/env python3
"""Checks that no include climbs a layer. The layers come from CMakeLists.txt:
    set(METARL_LAYERS core envs analysis agents sms app)            lowest first
    set(METARL_LAYERS_WITHOUT_LIBTORCH core envs analysis)         no <torch/...> include
A file under layer folder L may include "M/..." only for a layer M at or below L; a header of
its own layer is named by its folder too (no bare "x.h" for a file beside it); and a folder
without LibTorch includes no <torch/...> or <ATen/...> header.
  check_layering.py SOURCE_DIR     exit 1 listing each violation as file:line: what"""
import os
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def cmake_list(cmake_text, name):
    m = re.search(r'set\(\s*' + name + r'\s+([^)]*)\)', cmake_text)
    if not m:
        raise SystemExit(f'check_layering: CMakeLists.txt has no set({name} ...)')
    return m.group(1).split()


def sources(folder):
    for top, _, files in os.walk(folder):
        for f in sorted(files):
            if re.search(r'\.(h|hpp|cpp|cc|in)$', f):
                yield os.path.join(top, f)


def violations(root):
    cmake = open(os.path.join(root, 'CMakeLists.txt'), encoding='utf-8').read()
    layers = cmake_list(cmake, 'METARL_LAYERS')
    without_torch = set(cmake_list(cmake, 'METARL_LAYERS_WITHOUT_LIBTORCH'))
    rank = {name: i for i, name in enumerate(layers)}
    for layer in layers:
        folder = os.path.join(root, layer)
        if not os.path.isdir(folder):
            yield f'CMakeLists.txt: layer {layer} has no folder {layer}/'
            continue
        for path in sources(folder):
            rel = os.path.relpath(path, root)
            for number, line in enumerate(open(path, encoding='utf-8', errors='replace'), 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                bracket, target = m.groups()
                first = target.split('/')[0]
                if bracket == '<':
                    if layer in without_torch and first in ('torch', 'ATen', 'c10'):
                        yield f'{rel}:{number}: <{target}> in {layer}/, a layer without LibTorch'
                    continue
                if first in rank:
                    if rank[first] > rank[layer]:
                        yield f'{rel}:{number}: "{target}" climbs from {layer}/ (layer {rank[layer]}) ' \
                              f'to {first}/ (layer {rank[first]})'
                elif os.path.exists(os.path.join(os.path.dirname(path), target)):
                    yield f'{rel}:{number}: "{target}" is a header of this layer; name it by its folder ' \
                          f'("{os.path.relpath(os.path.join(os.path.dirname(rel), target))}")'
    return


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else '.'
    found = list(violations(root))
    for v in found:
        print(v)
    print(f'check_layering: {len(found)} violations')
    return 1 if found else 0


if __name__ == '__main__':
    sys.exit(main())
