#!/usr/bin/env sh
# help_check.sh SRC: every Python script of the repository answers --help through argparse (exit 0, a "usage:"
# line, and nothing run), and every bench/*.sh answers --help with exit 0 and a description. Exit 77 (skipped)
# without Debian's python3-h5py, python3-numpy and python3-matplotlib, which the scripts import.
# help_check.sh --programs SRC BIN: every option the sources (SRC/src, SRC/include) read is listed by the -help of
# every program that reads it (BIN/orbitfind, orbitcont, orbitevolve, orbitsweep); how, in the script below.
set -u
if [ "${1:-}" = --programs ]; then
  [ $# -eq 3 ] || { echo "usage: help_check.sh --programs SRC BIN"; exit 2; }
  [ -x /usr/bin/python3 ] || exit 77
  exec /usr/bin/python3 - "$2" "$3" << 'EOF'
# The reads: every PetscOptionsXxx/OFOptionsXxx call (not OFOptionsCall, which wraps a call) with a literal "-name",
# under the prefix of its
# PetscOptionsBegin block (in a function handed the block's PetscOptionsObject: the prefixes of the blocks it is
# called from; in <Obj>SetFromOptions with a prefix that is no literal: every literal prefix src/ gives
# <Obj>SetOptionsPrefix or <Obj>AppendOptionsPrefix), and every PetscOptionsGetXxx/PetscOptionsHasName, in a block
# or not; a PetscOptionsXxx query outside a block fails, as -help lists only what a block registers. A program reads
# what the functions reachable from its ProgramMain read (every identifier of a body that names a function of the
# sources counts as a call, callbacks included). Its -help must list every one.
import os, re, subprocess, sys

src, bindir = sys.argv[1], sys.argv[2]
PROGS = ['orbitfind', 'orbitcont', 'orbitevolve', 'orbitsweep']
# names built at run time, by the function that reads them
DYNAMIC = {'ParseAxis': ['-sweep_mu', '-sweep_mu_range', '-sweep_sigma', '-sweep_sigma_range']}
# options of PETSc objects that -help lists only in a configuration: looked for with these arguments added
CONFIG = {'-integ_ts_rosw_type': ['-integ_ts_type', 'rosw']}


def strip_comments(t):
    """comments blanked (their newlines kept), string and character literals kept"""
    out, i, n = [], 0, len(t)
    while i < n:
        if t.startswith('/*', i):
            j = t.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append('\n' * t.count('\n', i, j))
            i = j
        elif t.startswith('//', i):
            j = t.find('\n', i)
            i = n if j < 0 else j
        elif t[i] in '"\'':
            j = i + 1
            while j < n and t[j] != t[i]:
                j += 2 if t[j] == '\\' else 1
            out.append(t[i:j + 1])
            i = j + 1
        else:
            out.append(t[i])
            i += 1
    return ''.join(out)


def call_args(t, i):
    """t[i] is a call's '(': its top-level arguments"""
    depth, args, cur, j = 0, [], [], i
    while j < len(t):
        c = t[j]
        if c == '"':
            k = j + 1
            while t[k] != '"':
                k += 2 if t[k] == '\\' else 1
            cur.append(t[j:k + 1])
            j = k + 1
            continue
        if c in '([{':
            depth += 1
            if depth == 1:
                j += 1
                continue
        elif c in ')]}':
            depth -= 1
            if depth == 0:
                args.append(''.join(cur).strip())
                return args
        elif c == ',' and depth == 1:
            args.append(''.join(cur).strip())
            cur = []
            j += 1
            continue
        cur.append(c)
        j += 1
    raise ValueError('unbalanced call')


def literals(a):
    return re.findall(r'"((?:[^"\\]|\\.)*)"', a)


def literal_prefix(a):
    """a prefix argument: its literal, '' for NULL, None for an expression"""
    return literals(a)[0] if literals(a) else ('' if a == 'NULL' else None)


files = []
for top in ('src', 'include'):
    for d, _, fs in os.walk(os.path.join(src, top)):
        files += [os.path.join(d, f) for f in fs if f.endswith(('.c', '.h'))]
# include/private/options.h holds the OFOptions wrappers, which re-read the option their caller names
files = sorted(f for f in files if not f.endswith(os.path.join('private', 'options.h')))
text = {f: strip_comments(open(f).read()) for f in files}
DEF = re.compile(r'^(static\s+)?(?:inline\s+)?(?:PetscErrorCode|int|void|PetscBool|PetscReal|PetscInt)\s+\**(\w+)'
                 r'\s*\(([^;{]*)\)\s*\{', re.M)
funcs = {}  # name -> its definitions
for f, t in text.items():
    defs = list(DEF.finditer(t))
    for k, m in enumerate(defs):
        end = defs[k + 1].start() if k + 1 < len(defs) else len(t)
        funcs.setdefault(m.group(2), []).append(dict(name=m.group(2), file=f, static=bool(m.group(1)),
                                                     body=t[m.end():end], params=m.group(3), start=m.end()))


def key(d):
    return (d['name'], d['file'] if d['static'] else None)


def blocks(body):
    """the PetscOptionsBegin blocks of a body: (start, end, prefix argument)"""
    ends = [m.start() for m in re.finditer(r'\bPetscOptionsEnd\s*\(', body)]
    out = []
    for m in re.finditer(r'\bPetscOptionsBegin\s*\(', body):
        e = min([x for x in ends if x > m.start()] or [len(body)])
        out.append((m.start(), e, call_args(body, m.end() - 1)[1]))
    return out


READ = re.compile(r'\b(OFOptions(?!Call\b)\w+|'
                  r'PetscOptions(?:Real|Int|Enum|Bool|String|StringArray|RealArray|IntArray|EList|'
                  r'BoolArray|EnumArray|Scalar|ScalarArray|FList|Name|BoolGroup\w*)|PetscOptionsGet(?!Viewer)\w+|'
                  r'PetscOptionsHasName)\s*\(')
reads = {}  # function key -> its reads
for ds in funcs.values():
    for d in ds:
        body, rs = d['body'], []
        for m in READ.finditer(body):
            args = call_args(body, m.end() - 1)
            line = text[d['file']].count('\n', 0, d['start'] + m.start()) + 1
            where = '%s:%d' % (os.path.relpath(d['file'], src), line)
            if m.group(1).startswith('PetscOptionsGet') or m.group(1) == 'PetscOptionsHasName':
                prefix, name = literal_prefix(args[1]), args[2]
            else:
                blk = [b for b in blocks(body) if b[0] < m.start() < b[1]]
                name = args[0]
                if blk:
                    prefix = literal_prefix(blk[-1][2])
                elif 'PetscOptionsObject' in d['params']:
                    prefix = 'CALLER'
                else:
                    prefix = 'NONE'  # a PetscOptionsXxx query outside a block: no -help line
            rs.append(dict(fn=m.group(1), prefix=prefix, names=[x for x in literals(name) if x.startswith('-')],
                           expr=name, where=where))
        reads[key(d)] = rs


def resolve(name, fromfile):
    ds = funcs.get(name, [])
    return [d for d in ds if d['static'] and d['file'] == fromfile] or [d for d in ds if not d['static']]


edges = {}
for ds in funcs.values():
    for d in ds:
        toks = set(re.findall(r'\b[A-Za-z_]\w*\b', d['body']))
        edges[key(d)] = {key(e) for tok in toks for e in resolve(tok, d['file'])}


def reach(start):
    seen, todo = set(), [start]
    while todo:
        k = todo.pop()
        if k not in seen:
            seen.add(k)
            todo.extend(edges.get(k, ()))
    return seen


def owner_prefixes(fname):
    """<Obj>SetFromOptions: the literal prefixes src/ gives <Obj>SetOptionsPrefix/<Obj>AppendOptionsPrefix"""
    if not fname.endswith('SetFromOptions'):
        return set()
    call = re.compile(r'\b%s(?:Set|Append)OptionsPrefix\s*\(' % fname[:-len('SetFromOptions')])
    args = [call_args(t, m.end() - 1) for f, t in text.items() if f.startswith(os.path.join(src, 'src'))
            for m in call.finditer(t)]
    # a literal or NULL (one argument: a match in a message's text)
    return {literal_prefix(a[1]) for a in args if len(a) == 2} - {None}


def block_prefixes(d):
    out = set()
    for b in blocks(d['body']):
        p = literal_prefix(b[2])
        out |= {p} if p is not None else owner_prefixes(d['name'])
    return out


def prefixes(k, r):
    if r['prefix'] == 'CALLER':
        return {p for ds in funcs.values() for d in ds if k in edges[key(d)] for p in block_prefixes(d)}
    if r['prefix'] is None:
        return owner_prefixes(k[0])
    return {r['prefix']}


fail = 0
for prog in PROGS:
    need = {}
    for k in sorted(reach(('ProgramMain', os.path.join(src, 'src', prog + '_main.c'))), key=str):
        for r in reads.get(k, ()):
            names, pres = r['names'] or DYNAMIC.get(k[0]), prefixes(k, r)
            if not names:
                print('FAIL %s: %s(%s): no literal option name (list the names it reads in DYNAMIC)' %
                      (r['where'], r['fn'], r['expr']))
                fail = 1
            if 'NONE' in pres:
                print('FAIL %s: %s outside an options block: -help cannot list it' % (r['where'], r['fn']))
                fail = 1
            elif not pres:
                print('FAIL %s: %s: no prefix found for it' % (r['where'], r['fn']))
                fail = 1
            for p in pres - {'NONE'}:
                for n in names or ():
                    need.setdefault('-' + p + n[1:], r['where'])
    listed = {}
    for extra in [()] + sorted({tuple(CONFIG[n]) for n in need if n in CONFIG}):
        run = subprocess.run([os.path.join(bindir, prog), '-help'] + list(extra), capture_output=True, text=True,
                             timeout=300)
        if run.returncode != 0:
            print('FAIL %s: exit %d' % (' '.join((prog, '-help') + extra), run.returncode))
            print('\n'.join((run.stdout + run.stderr).splitlines()[-3:]))
            fail = 1
        listed[extra] = set(re.findall(r'^\s+(-\w+)[\s:<]', run.stdout, re.M))
    miss = [n for n in sorted(need) if n not in listed[tuple(CONFIG.get(n, ()))]]
    for n in miss:
        print('FAIL %s does not list %s (read at %s)' % (' '.join([prog, '-help'] + CONFIG.get(n, [])), n, need[n]))
    fail |= bool(miss)
    print('%s: %d options read, %d not listed by -help' % (prog, len(need), len(miss)))
if not fail:
    print('help_check --programs: -help lists every option each program reads: OK')
sys.exit(fail)
EOF
fi
src=$1
py=/usr/bin/python3
$py -c 'import h5py, numpy, matplotlib' 2>/dev/null || exit 77
cd "$src" || exit 1
if git rev-parse --git-dir > /dev/null 2>&1; then
  pys=$(git ls-files '*.py'); shs=$(git ls-files 'bench/*.sh')
else
  pys=$(find examples bench tools tests -name '*.py' | sort); shs=$(ls bench/*.sh)
fi
fail=0; n=0
for f in $pys; do
  n=$((n + 1))
  out=$(MPLBACKEND=Agg timeout 60 $py "$f" --help 2>&1); rc=$?
  if [ $rc -ne 0 ] || ! printf '%s\n' "$out" | grep -q '^usage:'; then
    echo "FAIL $f --help: exit $rc"; printf '%s\n' "$out" | tail -3; fail=1
  elif ! grep -q argparse "$f"; then
    echo "FAIL $f: does not take its options through argparse"; fail=1
  fi
done
for f in $shs; do
  n=$((n + 1))
  out=$(timeout 60 bash "$f" --help 2>&1); rc=$?
  if [ $rc -ne 0 ] || [ -z "$out" ]; then echo "FAIL $f --help: exit $rc"; printf '%s\n' "$out" | tail -3; fail=1; fi
done
[ $fail -eq 0 ] && echo "help_check: $n scripts answer --help: OK"
exit $fail
