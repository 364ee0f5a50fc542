#!/usr/bin/env python3
"""Every relative link in the repository's Markdown files points at a file that exists (and, for
a link into a Markdown file with #anchor, at one of its headings, slugged as GitHub does).
  check_links.py SOURCE_DIR      exit 1 listing each broken link as file:line: target"""
import os
import re
import sys

LINK = re.compile(r'(?<!\!)\[(?:[^\]\[]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+"[^"]*")?\)')
SKIP_DIRS = {'.git', 'node_modules'}


def markdown_files(root):
    for top, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if d not in SKIP_DIRS and not d.startswith('build')]
        for f in files:
            if f.endswith('.md'):
                yield os.path.join(top, f)


def outside_code(text):
    """The file's lines with fenced code blocks and inline code blanked (links there are text)."""
    lines, fence = [], False
    for line in text.split('\n'):
        if line.lstrip().startswith('```'):
            fence = not fence
            lines.append('')
            continue
        lines.append('' if fence or line.startswith('    ') else re.sub(r'`[^`]*`', '', line))
    return lines


def slugs(path):
    found, seen = set(), {}
    for line in outside_code(open(path, encoding='utf-8').read()):
        m = re.match(r'#{1,6}\s+(.*?)\s*#*\s*$', line)
        if not m:
            continue
        slug = re.sub(r'[^\w\- ]', '', m.group(1).strip().lower()).replace(' ', '-')
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        found.add(slug if n == 0 else f'{slug}-{n}')
    return found


def broken_links(root):
    for path in sorted(markdown_files(root)):
        for number, line in enumerate(outside_code(open(path, encoding='utf-8').read()), 1):
            for target in LINK.findall(line):
                if re.match(r'[a-z]+:', target) or target.startswith('#'):
                    continue  # a URL, or an anchor in the same file (not checked)
                file, _, anchor = target.partition('#')
                resolved = os.path.normpath(os.path.join(os.path.dirname(path), file))
                if not os.path.exists(resolved):
                    yield f'{os.path.relpath(path, root)}:{number}: {target} (no such file)'
                elif anchor and resolved.endswith('.md') and anchor not in slugs(resolved):
                    yield f'{os.path.relpath(path, root)}:{number}: {target} (no such heading)'


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else '.'
    broken = list(broken_links(root))
    for b in broken:
        print(b)
    checked = sum(1 for _ in markdown_files(root))
    print(f'check_links: {checked} Markdown files, {len(broken)} broken links')
    return 1 if broken else 0


if __name__ == '__main__':
    sys.exit(main())
