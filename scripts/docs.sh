#!/usr/bin/env bash
# Regenerate the numbers of README.md and docs/*.md from the shipped studies.
#
#   bash scripts/docs.sh [BINARY]      # BINARY defaults to target/release/mitigate
#
# Every number a page quotes from a study's results sits in a generated
# block, between a start marker and `<!-- end generated -->`, each on a line
# of its own. A start marker is one of
#
#   <!-- generated: STEM "HEADING" -->              the whole section
#   <!-- generated: STEM "HEADING" table N -->      its N-th table (N = 1 if left out)
#   <!-- generated: STEM "HEADING" paragraph N -->  its N-th paragraph that is
#                                                   not a table (negative: from the end)
#   <!-- generated: STEM timing -->                 the run's own summary line
#
# STEM names the shipped study studies/STEM.ron; HEADING is a `## HEADING`
# of the report.md that `mitigate run` writes for it (the section runs to
# the next `## `). The script
#   (a) runs each study a page names, once, with BINARY into
#       ${DOCS_REPORTS:-/tmp/mitigate-docs}/STEM, with the cache
#       ${DOCS_CACHE:-/tmp/mitigate-docs-cache} (--cache DIR --quiet --yes);
#       studies with a timing block first;
#   (b) replaces each block's content with what it names. A timing block
#       takes the summary line of the last run of the same binary that
#       computed every run itself (none from the cache), which the script
#       keeps in DOCS_REPORTS/STEM.timing with the cores, CPU and date;
#       without one the block stays as it is (an empty one says the run was
#       served from the cache). So running the script twice gives the same
#       files; for a fresh measurement give an empty DOCS_CACHE.
# Markers inside fenced code blocks are ignored. The cache's key holds the
# model version, not the build: after a code change that keeps the model
# version give a fresh DOCS_CACHE, or the pages show the old build's runs.
# It fails (exit 1), before writing any page, when a marker cannot be read,
# names a study, section, table or paragraph that is not there, or a block
# is not closed; it fails when a study does not run cleanly (exit 3, failed
# runs, included). It writes only the pages whose blocks changed.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
if [ -n "${1:-}" ]; then
    bin=$(realpath "$1")
else
    bin="$root/target/release/mitigate"
fi
[ -x "$bin" ] || { echo "docs.sh: no executable mitigate at $bin (build it: cargo build --release, or give its path)" >&2; exit 1; }
reports=${DOCS_REPORTS:-/tmp/mitigate-docs}
cache=${DOCS_CACHE:-/tmp/mitigate-docs-cache}
mkdir -p "$reports"
reports=$(realpath "$reports")
cd "$root"
shopt -s nullglob
pages=(README.md docs/*.md)

# The markers: read, checked, listed and filled (python3, standard library only).
fill_py=$(cat <<'PY'
import json, re, sys, os

START = re.compile(r'^<!-- generated: ([A-Za-z0-9._-]+) (?:"([^"]+)"(?: (table|paragraph)(?: (-?[0-9]+))?)?|(timing)) -->$')
END = '<!-- end generated -->'
RUN = re.compile(r'^(\d+) runs \((\d+) computed, (\d+) from cache, (\d+) failed\) in ([0-9.]+) s')

def die(msg):
    sys.stderr.write('docs.sh: ' + msg + '\n')
    sys.exit(1)

def blocks(path):
    """Every block of a page: (start line, end line, stem, heading, selector, n)."""
    lines = open(path, encoding='utf-8').read().split('\n')
    out, fence, open_at = [], False, None
    for i, line in enumerate(lines):
        s = line.strip()
        if s.startswith('```'):
            fence = not fence
            continue
        if fence:
            continue
        if s.startswith('<!-- generated'):
            m = START.match(s)
            if not m:
                die(f'{path}:{i+1}: cannot read the marker {s!r}')
            if open_at is not None:
                die(f'{path}:{i+1}: a block starts inside the block of line {open_at[0]+1}')
            stem, heading, sel, n, timing = m.groups()
            if timing:
                open_at = (i, stem, None, 'timing', None)
            else:
                open_at = (i, stem, heading, sel or 'section', int(n) if n is not None else None)
        elif s.startswith('<!-- end generated'):
            if s != END:
                die(f'{path}:{i+1}: cannot read the end marker {s!r}')
            if open_at is None:
                die(f'{path}:{i+1}: an end marker without a block')
            out.append((open_at[0], i) + open_at[1:])
            open_at = None
    if open_at is not None:
        die(f'{path}:{open_at[0]+1}: the block is not closed ({END})')
    return lines, out

def sections(report):
    secs, cur = {}, None
    for line in open(report, encoding='utf-8').read().split('\n'):
        if line.startswith('## '):
            cur = line[3:].strip()
            secs[cur] = []
        elif line.startswith('# '):
            cur = None
        elif cur is not None:
            secs[cur].append(line)
    return secs

def chunks(body):
    """The body's blank-line separated chunks, each marked as table or not."""
    out, cur = [], []
    for line in body + ['']:
        if line.strip():
            cur.append(line)
        elif cur:
            out.append(cur)
            cur = []
    return [(all(l.lstrip().startswith('|') for l in c), c) for c in out]

def content(reports, binsum, where, stem, heading, sel, n, old):
    if sel == 'timing':
        line = open(os.path.join(reports, stem + '.out'), encoding='utf-8').readline().strip()
        m = RUN.match(line)
        if not m:
            die(f'{where}: the run of {stem} printed {line!r}, not "N runs (... computed, ... from cache, ... failed) in X s"')
        saved = os.path.join(reports, stem + '.timing')
        if os.path.exists(saved):
            s = open(saved, encoding='utf-8').read().split('\n')
            if s[0] == binsum:
                return [s[1]]
        if any(l.strip() for l in old):
            sys.stderr.write(f'docs.sh: {where}: no cold run of {stem} with this binary ({m.group(2)} of {m.group(1)} runs computed): its timing block is kept\n')
            return None
        sys.stderr.write(f'docs.sh: {where}: {stem} was served from the cache: its timing block says so\n')
        return [f'`mitigate run studies/{stem}.ron`: ' + line.split('; report in')[0]]
    report = os.path.join(reports, stem, 'report.md')
    if not os.path.exists(report):
        die(f'{where}: no report {report}')
    secs = sections(report)
    if heading not in secs:
        die(f'{where}: {stem}/report.md has no section "{heading}" (it has: ' + '; '.join(f'"{h}"' for h in secs) + ')')
    body = secs[heading]
    while body and not body[0].strip():
        body = body[1:]
    while body and not body[-1].strip():
        body = body[:-1]
    if sel == 'section':
        return body + ['', provenance(reports, where, stem, heading)]
    want = [c for t, c in chunks(body) if t == (sel == 'table')]
    k = 1 if n is None else n
    if k == 0 or abs(k) > len(want):
        die(f'{where}: section "{heading}" of {stem}/report.md has {len(want)} {sel}(s), not a {sel} {k}')
    return want[k - 1 if k > 0 else k] + ['', provenance(reports, where, stem, heading)]

def provenance(reports, where, stem, heading):
    """The line under a block: which study, section, model and build produced it."""
    path = os.path.join(reports, stem, 'manifest.json')
    try:
        m = json.load(open(path, encoding='utf-8'))
        model, tool, digest = m['model_version'], m['tool_version'], m['study_hash'][:12]
    except (OSError, ValueError, KeyError) as e:
        die(f'{where}: cannot read {path} ({e})')
    return (f'<sub>From `mitigate run studies/{stem}.ron`, section "{heading}": model `{model}`, '
            f'mitigate {tool}, study file sha256 {digest}… (regenerated by `scripts/docs.sh`).</sub>')

def main():
    cmd = sys.argv[1]
    if cmd == 'list':
        timing, other = [], []
        for page in sys.argv[2:]:
            for b in blocks(page)[1]:
                stem, sel = b[2], b[4]
                lst = timing if sel == 'timing' else other
                if stem not in lst:
                    lst.append(stem)
        print(' '.join(timing + [s for s in other if s not in timing]))
        return
    reports, binsum = sys.argv[2], sys.argv[3]
    new_pages = {}
    for page in sys.argv[4:]:
        lines, bl = blocks(page)
        out, last = [], 0
        for (a, b, stem, heading, sel, n) in bl:
            where = f'{page}:{a+1}'
            old = lines[a+1:b]
            c = content(reports, binsum, where, stem, heading, sel, n, old)
            out += lines[last:a+1]
            out += old if c is None else [''] + c + ['']
            last = b
        out += lines[last:]
        new_pages[page] = '\n'.join(out)
    changed = 0
    for page, text in new_pages.items():
        if open(page, encoding='utf-8').read() != text:
            with open(page + '.tmp', 'w', encoding='utf-8') as f:
                f.write(text)
            os.replace(page + '.tmp', page)
            sys.stderr.write(f'docs.sh: {page} updated\n')
            changed += 1
    sys.stderr.write(f'docs.sh: {changed} of {len(new_pages)} pages changed\n')

main()
PY
)

# the studies the pages name, those with a timing block first
studies=$(python3 -c "$fill_py" list "${pages[@]}")
binsum=$(sha256sum "$bin" | cut -c1-64)
start_all=$(date +%s)
for stem in $studies; do
    [ -f "studies/$stem.ron" ] || { echo "docs.sh: a marker names study '$stem', but studies/$stem.ron does not exist" >&2; exit 1; }
done
for stem in $studies; do
    echo "docs.sh: run studies/$stem.ron" >&2
    code=0
    "$bin" run "studies/$stem.ron" --out "$reports/$stem" --cache "$cache" --quiet --yes \
        >"$reports/$stem.out" 2>"$reports/$stem.err" || code=$?
    if [ "$code" -ne 0 ]; then
        cat "$reports/$stem.out" "$reports/$stem.err" >&2
        echo "docs.sh: studies/$stem.ron failed (exit $code); no page was changed" >&2
        exit 1
    fi
    line=$(head -n 1 "$reports/$stem.out")
    echo "$line" >&2
    # a run that computed every run itself is a measurement: keep it for the timing blocks
    if [[ "$line" =~ ^([0-9]+)\ runs\ \(([0-9]+)\ computed, ]] && [ "${BASH_REMATCH[1]}" = "${BASH_REMATCH[2]}" ]; then
        cpu=$(grep -m1 '^model name' /proc/cpuinfo 2>/dev/null | cut -d: -f2- | sed 's/^ *//')
        printf '%s\n`mitigate run studies/%s.ron`: %s (%s cores, %s, %s)\n' "$binsum" "$stem" "${line%%; report in*}" \
            "$(nproc)" "${cpu:-unknown CPU}" "$(date -u +%F)" >"$reports/$stem.timing"
    fi
done
echo "docs.sh: studies ran in $(( $(date +%s) - start_all )) s" >&2

python3 -c "$fill_py" fill "$reports" "$binsum" "${pages[@]}"
