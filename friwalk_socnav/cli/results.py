"""
Regenerate doc/results.md: `evaluate compare`, `crowd`, `peers`, `frontier`.

    python -m friwalk_socnav.cli.results [--n 100] [--seed 0] [--crowd FILE]
        [--out out/results] [--jobs J]

Runs, with this interpreter (`make results` uses .venv):

    evaluate compare --scenarios N --seed S --out OUT/compare
    evaluate crowd FILE --runs N --seed S --out OUT/crowd
    evaluate peers --scenarios N --seed S --crowd FILE --runs N --out OUT/peers
    evaluate frontier --scenarios N --seed S --out OUT/frontier
    evaluate frontier --scenarios N --seed S --humans mix --out OUT/frontier_mix
    evaluate frontier --scenarios N --seed S --humans mix --tracking-noise 0.02,0.002
        --out OUT/frontier_mix_noise

then the per-step timing beside ORCA and HL (friwalk_socnav.navground_plugin.timing), and
writes the tables between the `<!-- results:begin -->` and `<!-- results:end -->` markers of
doc/results.md (`--readme` names another file; everything outside the block is left alone);
the frontier plots are copied to results/ beside that file (doc/results/), which it shows.
The crowd file defaults to $FRIWALK_PEDESTRIANS, else
../shared/data/pedestrians/crowds_zara01.txt beside the repository.
Exit status 2 with a one-line message on bad input.
"""
import argparse
import os
import platform
import re
import shutil
import subprocess
import sys

# the source tree (this module runs from the editable install, `make results`)
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BEGIN, END = '<!-- results:begin -->', '<!-- results:end -->'
DEFAULT_CROWD = os.path.join('..', 'shared', 'data', 'pedestrians', 'crowds_zara01.txt')
FIGURES = 'results'     # beside doc/results.md: doc/results/, tracked with it
# (output folder, extra frontier arguments, what the figure shows)
FRONTIERS = (('frontier', [], 'Table I protocol, unaware humans'),
             ('frontier_mix', ['--humans', 'mix'], 'Table I protocol, humans drawn from '
              'unaware, reactive and erratic'),
             ('frontier_mix_noise', ['--humans', 'mix', '--tracking-noise', '0.02,0.002'],
              'the same humans seen through mocap tracking noise (2 cm gait sway, 2 mm white '
              'noise)'))


def _fail(msg):
    sys.stderr.write(f'results: error: {msg}\n')
    sys.exit(2)


def _evaluate(args):
    cmd = [sys.executable, '-m', 'friwalk_socnav.cli.evaluate', *args]
    sys.stderr.write('>>> evaluate ' + ' '.join(args) + '\n')
    proc = subprocess.run(cmd, cwd=REPO, stdout=subprocess.DEVNULL, check=False)
    if proc.returncode != 0:
        _fail(f"evaluate {' '.join(args)} exited with {proc.returncode}")


def _demote(markdown):
    """Headings of the generated tables become level-4 headings inside the results block."""
    return re.sub(r'^#+ ', '#### ', markdown.strip(), flags=re.M)


def _read(path):
    with open(path, encoding='utf-8') as fh:
        return fh.read()


def _copy_figures(out, readme_dir):
    """Copy each frontier's frontier.png to results/<name>.png there; return the links."""
    folder = os.path.join(readme_dir, FIGURES)
    os.makedirs(folder, exist_ok=True)
    links = []
    for name, _, _ in FRONTIERS:
        shutil.copyfile(os.path.join(out, name, 'frontier.png'),
                        os.path.join(folder, f'{name}.png'))
        links.append(f"{FIGURES.replace(os.sep, '/')}/{name}.png")
    return links


def main(argv=None):
    """Run everything and rewrite the results block; return 0."""
    p = argparse.ArgumentParser(description=__doc__.strip().split('\n')[0])
    p.add_argument('--n', type=int, default=100, help='scenarios and crowd windows (100)')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--crowd', default=os.environ.get('FRIWALK_PEDESTRIANS', DEFAULT_CROWD))
    p.add_argument('--out', default=os.path.join('out', 'results'))
    p.add_argument('--jobs', type=int, default=os.cpu_count() or 1)
    p.add_argument('--readme', default=os.path.join(REPO, 'doc', 'results.md'),
                   help='the markdown file whose results block is rewritten (doc/results.md)')
    a = p.parse_args(argv)
    if a.n < 1:
        _fail('--n must be >= 1')
    crowd = a.crowd if os.path.isabs(a.crowd) else os.path.normpath(os.path.join(REPO, a.crowd))
    if not os.path.isfile(crowd):
        _fail(f'pedestrian file {crowd} does not exist (set --crowd or FRIWALK_PEDESTRIANS)')
    readme = _read(a.readme)
    if BEGIN not in readme or END not in readme:
        _fail(f'{a.readme} has no {BEGIN} ... {END} block')
    out = a.out if os.path.isabs(a.out) else os.path.join(REPO, a.out)
    crowd_arg = os.path.relpath(crowd, REPO) if crowd.startswith(os.path.dirname(REPO)) \
        else crowd
    common = ['--seed', str(a.seed), '--jobs', str(a.jobs)]
    runs = [
        ['compare', '--scenarios', str(a.n), *common, '--out', os.path.join(out, 'compare')],
        ['crowd', crowd, '--runs', str(a.n), *common, '--out', os.path.join(out, 'crowd')],
        ['peers', '--scenarios', str(a.n), '--crowd', crowd, '--runs', str(a.n), *common,
         '--out', os.path.join(out, 'peers')],
    ] + [['frontier', '--scenarios', str(a.n), *extra, *common, '--out', os.path.join(out, name)]
         for name, extra, _ in FRONTIERS]
    for args in runs:
        _evaluate(args)
    figures = _copy_figures(out, os.path.dirname(os.path.abspath(a.readme)))
    sys.path.insert(0, REPO)
    from friwalk_socnav.navground_plugin.timing import format_peer_times, peer_step_times
    timing = peer_step_times()
    rel = os.path.relpath(out, REPO)
    shown = [
        f'evaluate compare --scenarios {a.n} --seed {a.seed} --out {rel}/compare',
        f'evaluate crowd {crowd_arg} --runs {a.n} --seed {a.seed} --out {rel}/crowd',
        f'evaluate peers --scenarios {a.n} --seed {a.seed} --crowd {crowd_arg} --runs {a.n} '
        f'--out {rel}/peers',
    ] + [f"evaluate frontier --scenarios {a.n} --seed {a.seed} {' '.join(extra)}".rstrip()
         + f' --out {rel}/{name}' for name, extra, _ in FRONTIERS]
    frontier_blocks = []
    for (name, _, what), figure in zip(FRONTIERS, figures):
        frontier_blocks += [_demote(_read(os.path.join(out, name, 'frontier.md'))), '',
                            f'![Frontier, {what}]({figure})', '']
    block = [
        BEGIN,
        '<!-- generated by `make results` (friwalk_socnav/cli/results.py); '
        'edits here are overwritten -->',
        '',
        'Produced by `make results`, which runs (in `.venv`, with the default parameters):',
        '',
        '```bash',
        *shown,
        '```',
        '',
        _demote(_read(os.path.join(out, 'compare', 'table.md'))),
        '',
        _demote(_read(os.path.join(out, 'crowd', 'table.md'))),
        '',
        _demote(_read(os.path.join(out, 'peers', 'table.md'))),
        '',
        *frontier_blocks,
        '#### Compute time per control step beside navground (this machine: '
        f'{platform.machine()}, Python {platform.python_version()})',
        '',
        f"Median over {timing['states']} random states per row (neighbours in a 4 m disc in "
        'front of the robot), each timed over '
        f"{timing['repeats']} calls, all methods in the same run; navground "
        f"{timing['navground_version']}. Timings vary with the machine; the ratios less.",
        '',
        format_peer_times(timing).strip(),
        '',
        END,
    ]
    readme = _read(a.readme)     # again: others may have edited it during the runs
    if BEGIN not in readme or END not in readme:
        _fail(f'{a.readme} lost its {BEGIN} ... {END} block during the runs')
    head, rest = readme.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    with open(a.readme, 'w', encoding='utf-8') as fh:
        fh.write(head + '\n'.join(block) + tail)
    sys.stderr.write(f'results: tables written to {a.readme} (outputs in {out})\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
