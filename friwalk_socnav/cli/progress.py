"""
Progress reporting of long CLI runs on stderr.

On a terminal: one line updated in place (at most 10 times a second). Otherwise (logs, CI,
pipes): a start line, a line at every quarter and an end line, so logs stay short.
"""
import multiprocessing
import sys
import time


class Progress:
    """Counts `total` units of work labelled `label`; call update(done), then finish()."""

    def __init__(self, total, label, stream=None, unit='runs'):
        self.total = max(int(total), 0)
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, 'isatty', lambda: False)())
        self.t0 = time.perf_counter()
        self._last_draw = 0.0
        self._last_quarter = 0
        self._write(f'{self.label}: {self.total} {self.unit}\n')

    def _write(self, text):
        try:
            self.stream.write(text)
            self.stream.flush()
        except (OSError, ValueError):
            pass

    def elapsed(self):
        """Seconds since the start."""
        return time.perf_counter() - self.t0

    def update(self, done):
        """Report that `done` of `total` units are finished."""
        if self.total <= 0:
            return
        if self.tty:
            now = time.perf_counter()
            if now - self._last_draw >= 0.1 or done >= self.total:
                self._last_draw = now
                self._write(f'\r{self.label}: {done}/{self.total} {self.unit} '
                            f'({100.0 * done / self.total:5.1f} %, {self.elapsed():.1f} s)')
        else:
            quarter = (4 * done) // self.total
            if quarter > self._last_quarter and done < self.total:
                self._last_quarter = quarter
                self._write(f'{self.label}: {done}/{self.total} {self.unit} '
                            f'({self.elapsed():.1f} s)\n')

    def finish(self, extra=''):
        """Write the final line with the elapsed time."""
        if self.tty and self.total > 0:
            self._write('\n')
        self._write(f'{self.label}: done, {self.total} {self.unit} in {self.elapsed():.1f} s'
                    f'{extra}\n')


def map_in_order(func, tasks, jobs, label):
    """
    Return ([func(task) for task in tasks], progress), on `jobs` processes when jobs > 1.

    func must be a top-level function (a 'spawn' pool pickles it; spawn is safe on every
    platform). Results come back in task order (imap), so the output does not depend on
    scheduling. The Progress is returned unfinished, for the caller's closing words.
    """
    jobs = max(1, min(int(jobs), len(tasks)))
    progress = Progress(len(tasks), label,
                        unit=f"runs on {jobs} process{'es' if jobs > 1 else ''}")
    results = []
    if jobs == 1:
        for task in tasks:
            results.append(func(task))
            progress.update(len(results))
    else:
        ctx = multiprocessing.get_context('spawn')
        chunk = max(1, len(tasks) // (jobs * 8))
        with ctx.Pool(jobs) as pool:
            for result in pool.imap(func, tasks, chunksize=chunk):
                results.append(result)
                progress.update(len(results))
    return results, progress
