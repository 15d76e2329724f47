"""Progress on stderr for the long commands (``nonholo demo``, ``nonholo sweep``): a tqdm bar
when the stream is a TTY and tqdm is installed, plain lines elsewhere (a log, CI), nothing when
quiet."""

from __future__ import annotations

import sys
from typing import Any, TextIO

__all__ = ["Progress"]


class Progress:
    """Counts ``total`` steps of ``unit`` under the label ``desc``.

    On a TTY with tqdm: a bar; :meth:`write` prints above it. Elsewhere: with ``lines="each"``
    every :meth:`update` note is printed, with ``lines="tenths"`` one count line per tenth of the
    total (``"desc: k/total units (f failed)"``). ``quiet``: nothing at all.
    """

    def __init__(
        self,
        total: int,
        *,
        desc: str,
        unit: str,
        quiet: bool = False,
        stream: TextIO | None = None,
        initial: int = 0,
        lines: str = "tenths",
    ) -> None:
        if lines not in ("tenths", "each"):
            raise ValueError(f"lines must be 'tenths' or 'each', got {lines!r}")
        self.total, self.count, self.failed = total, initial, 0
        self.desc, self.unit, self.lines = desc, unit, lines
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = quiet
        self.bar: Any = None
        self.step = max(1, -(-total // 10))
        if quiet:
            return
        isatty = getattr(self.stream, "isatty", None)
        if callable(isatty) and isatty():
            try:
                from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]
            except ImportError:
                pass
            else:
                self.bar = tqdm(total=total, initial=initial, file=self.stream, unit=unit, desc=desc)

    def update(self, note: str = "", *, failed: bool = False) -> None:
        """One step done (``note``: what it was; ``failed``: counted apart)."""
        self.count += 1
        self.failed += int(failed)
        if self.quiet:
            return
        if self.bar is not None:
            if note:
                self.bar.set_postfix_str(note, refresh=False)
            self.bar.update(1)
        elif self.lines == "each":
            if note:
                print(note, file=self.stream)
        elif self.count % self.step == 0 or self.count == self.total:
            line = f"{self.desc}: {self.count}/{self.total} {self.unit}s ({self.failed} failed)"
            print(line, file=self.stream)

    def write(self, line: str) -> None:
        """A line that does not break the bar (nothing when quiet)."""
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream)

    def close(self) -> None:
        """Ends the bar."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
