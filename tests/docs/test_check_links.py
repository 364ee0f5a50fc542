#!/usr/bin/env python3
"""check_links.py finds what it should on a synthetic tree: a missing file, a missing heading;
and passes links to files, folders and headings that exist, and links inside code."""
import os
import subprocess
import sys
import tempfile

checker = sys.argv[1]
with tempfile.TemporaryDirectory() as root:
    os.makedirs(f'{root}/docs/results')
    open(f'{root}/docs/results/page.md', 'w').write('# A page\n\n## The 10 × 2 table\n\n[up](../index.md)\n')
    open(f'{root}/docs/index.md', 'w').write(
        '# Index\n[page](results/page.md) [heading](results/page.md#the-10--2-table) [folder](results/)\n'
        '[gone](results/missing.md) [bad heading](results/page.md#no-such)\n'
        '`[in code](nowhere.md)`\n```\n[fenced](nowhere.md)\n```\n[web](https://example.org/x.md)\n')
    run = subprocess.run([sys.executable, checker, root], capture_output=True, text=True)
    lines = run.stdout.strip().split('\n')
    expected = ['docs/index.md:3: results/missing.md (no such file)',
                'docs/index.md:3: results/page.md#no-such (no such heading)']
    assert run.returncode == 1, run.stdout
    assert lines[:-1] == expected, lines
    assert lines[-1] == 'check_links: 2 Markdown files, 2 broken links', lines[-1]
print('test_check_links: ok')
