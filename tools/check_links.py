#!/usr/bin/env python3
"""Check the relative links of the repository's Markdown files.

For every tracked .md file (git ls-files; every .md under the root when git is not available), each inline
link or image [text](target) outside code blocks and code spans is checked:
  - a relative target (no scheme, not starting with '/') must name a file or directory of the repository that
    exists and that git tracks (so that a clone has it);
  - a target's #fragment, in the same file or another .md, must be the GitHub anchor of one of its headings.
Absolute URLs (http:, https:, mailto:) are not fetched. Every table (a header row, then a delimiter row) must have
the header's number of cells in every row and end at a blank line (GitHub takes a following text line for a row).
With --width W, a line longer than W characters (code
blocks included) is an error too. Exits 1 and prints FILE:LINE: what for each broken link or long line, 0 when
there is none.
"""
import argparse
import os
import re
import subprocess
import sys

LINK = re.compile(r'!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+"[^"]*")?\s*\)')
FENCE = re.compile(r'^\s*(```|~~~)')
SCHEME = re.compile(r'^[a-zA-Z][a-zA-Z0-9+.-]*:')


def tracked_files(root):
    """The files git tracks under root (relative paths), or None when git is not available."""
    try:
        out = subprocess.run(['git', '-C', root, 'ls-files', '-z'], check=True, capture_output=True).stdout
        return set(f for f in out.decode().split('\0') if f)
    except (OSError, subprocess.CalledProcessError):
        return None


def md_files(root, tracked):
    if tracked is not None:
        return sorted(f for f in tracked if f.endswith('.md'))
    found = []
    for d, dirs, files in os.walk(root):
        dirs[:] = [x for x in dirs if not x.startswith('.') and not x.startswith('build')]
        found += [os.path.relpath(os.path.join(d, f), root) for f in files if f.endswith('.md')]
    return sorted(found)


def is_tracked(rel, tracked):
    """A tracked file, or a directory holding one (a clone has it); True without git."""
    if tracked is None or rel in tracked or rel == '.':
        return True
    return any(f.startswith(rel + '/') for f in tracked)


def text_lines(path):
    """(line number, text) of the lines outside fenced code blocks, code spans removed."""
    fenced = False
    with open(path, encoding='utf-8') as f:
        for n, line in enumerate(f, 1):
            if FENCE.match(line):
                fenced = not fenced
                continue
            if not fenced:
                yield n, re.sub(r'`[^`]*`', '', line)


def slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    h = re.sub(r'`([^`]*)`', r'\1', heading.strip().lower())
    h = re.sub(r'\[([^\]]*)\]\([^)]*\)', r'\1', h)
    h = re.sub(r'[^\w\- ]', '', h)
    return h.replace(' ', '-')


def cells(line):
    """The cells of a table row; pipes inside code spans and escaped pipes do not separate cells."""
    t = re.sub(r'`[^`]*`', lambda m: 'x' * len(m.group(0)), line.strip()).replace('\\|', 'xx')
    t = t[1:] if t.startswith('|') else t
    t = t[:-1] if t.endswith('|') else t
    return len(t.split('|'))


DELIM = re.compile(r'^\s*\|?\s*:?-+:?\s*(\|\s*:?-+:?\s*)*\|?\s*$')


def table_errors(path):
    """(line, what) for each table row whose cell count differs from its header's, or a table not ended by a blank
    line."""
    out, fenced = [], False
    with open(path, encoding='utf-8') as f:
        lines = f.read().split('\n')
    i = 0
    while i < len(lines):
        line = lines[i]
        if FENCE.match(line):
            fenced = not fenced
        elif not fenced and '|' in line and i + 1 < len(lines) and DELIM.match(lines[i + 1]) and '-' in lines[i + 1]:
            n = cells(line)
            if cells(lines[i + 1]) != n:
                out.append((i + 2, 'table delimiter row has %d cells, its header %d' % (cells(lines[i + 1]), n)))
            j = i + 2
            while j < len(lines) and lines[j].strip() and '|' in lines[j]:
                if cells(lines[j]) != n:
                    out.append((j + 1, 'table row has %d cells, its header %d' % (cells(lines[j]), n)))
                j += 1
            if j < len(lines) and lines[j].strip():
                out.append((j + 1, 'a text line right after a table (GitHub shows it as a row): leave a blank line'))
            i = j
            continue
        i += 1
    return out


def anchors(path, cache={}):
    if path not in cache:
        seen, out = {}, set()
        for _, line in text_lines(path):
            m = re.match(r'^#{1,6}\s+(.*?)\s*#*\s*$', line)
            if m:
                s = slug(m.group(1))
                k = seen.get(s, 0)
                seen[s] = k + 1
                out.add(s if k == 0 else '%s-%d' % (s, k))
        cache[path] = out
    return cache[path]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('root', nargs='?', default=os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'),
                    help='repository root (default: the parent of this script\'s directory)')
    ap.add_argument('--width', type=int, default=0, metavar='W',
                    help='also report lines longer than W characters (default 0: no limit)')
    ap.add_argument('-q', '--quiet', action='store_true', help='print only the broken links')
    args = ap.parse_args()
    root = os.path.abspath(args.root)
    bad = nlinks = 0
    tracked = tracked_files(root)
    files = md_files(root, tracked)
    for rel in files:
        path = os.path.join(root, rel)
        for n, what in table_errors(path):
            print('%s:%d: %s' % (rel, n, what))
            bad += 1
        if args.width > 0:
            with open(path, encoding='utf-8') as f:
                for n, line in enumerate(f, 1):
                    if len(line.rstrip('\n')) > args.width:
                        print('%s:%d: line of %d characters (at most %d)' % (rel, n, len(line.rstrip('\n')),
                                                                          args.width))
                        bad += 1
        for n, line in text_lines(path):
            for m in LINK.finditer(line):
                target = m.group(1)
                if SCHEME.match(target) or target.startswith('/'):
                    continue
                nlinks += 1
                name, _, frag = target.partition('#')
                dest = os.path.normpath(os.path.join(os.path.dirname(path), name)) if name else path
                why = None
                if not os.path.exists(dest):
                    why = 'no such file'
                elif not os.path.commonpath([root, dest]) == root:
                    why = 'outside the repository'
                elif not is_tracked(os.path.relpath(dest, root), tracked):
                    why = 'not tracked by git (a clone does not have it)'
                elif frag and dest.endswith('.md') and frag.lower() not in anchors(dest):
                    why = 'no heading with anchor #' + frag
                if why:
                    print('%s:%d: %s: %s' % (rel, n, target, why))
                    bad += 1
    if not args.quiet:
        print('check_links: %d .md files, %d relative links, %d errors' % (len(files), nlinks, bad))
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
