"""`gcs shell`: the one-shot commands, interactively, on one open link.

- Line editing, history (saved to $GCS_HISTORY or ~/.local/state/gcs/history) and tab
  completion of commands, sub-commands, flight modes, parameter names (once `param
  list` or `param get` has seen them), condition names and file names (stdlib readline).
- A status line on the terminal's top row keeps showing mode, armed state, altitude,
  speed, battery, GPS and link while you type: the rest of the screen scrolls below it
  (a VT100 scroll region), so updating it never disturbs the line being edited.
- Vehicle STATUSTEXTs are printed before the next prompt, never in the middle of typing.
- Each line runs exactly like the one-shot command (same parser, same output, `--json`
  works); the shell prints `[exit N]` after a command that failed.
"""

from __future__ import annotations

import os
import shlex
import shutil
import sys
import threading

from ..protocols import conditions, modes
from ..session import EXIT_OK, EXIT_USAGE, Output
from . import dashboard
from .dispatch import run_parsed
from .tree import COMMAND_TREE, UsageError

SHELL_WORDS = ["help", "quit", "exit"]
FILE_ARGS = {("mission", "upload"), ("mission", "download"), ("param", "save"), ("param", "load"),
             ("param", "diff"), ("plot",), ("log", "info")}


def history_path() -> str:
    env = os.environ.get("GCS_HISTORY")
    if env:
        return env
    state = os.environ.get("XDG_STATE_HOME") or os.path.join(os.path.expanduser("~"), ".local", "state")
    return os.path.join(state, "gcs", "history")


def _files(prefix: str) -> list[str]:
    d, base = os.path.split(prefix)
    try:
        names = os.listdir(d or ".")
    except OSError:
        return []
    out = []
    for n in sorted(names):
        if n.startswith(base) and not (n.startswith(".") and not base.startswith(".")):
            p = os.path.join(d, n)
            out.append(p + "/" if os.path.isdir(p) else p)
    return out


def completions(words: list[str], text: str, param_names=()) -> list[str]:
    """Candidates for the word being typed (`text`), after the complete `words` before it. Pure."""
    if not words:
        return [w for w in list(COMMAND_TREE) + SHELL_WORDS if w.startswith(text)]
    cmd = words[0]
    subs = COMMAND_TREE.get(cmd)
    if text.startswith("-"):
        return []
    if cmd == "mode" and len(words) == 1:
        return modes.complete(text)
    if cmd == "wait":
        out = []
        for name, (kind, _) in sorted(conditions.VARIABLES.items()):
            cand = name if kind == "bool" else name + ("=" if kind == "text" else "")
            if cand.startswith(text):
                out.append(cand)
        if text.startswith("mode="):
            out = ["mode=" + m for m in modes.complete(text[5:])]
        return out
    if subs and len(words) == 1:
        return [s for s in subs if s.startswith(text)]
    key = tuple(words[:2]) if subs else (cmd,)
    if cmd == "param" and len(words) >= 2 and words[1] in ("get", "set") and (words[1] == "get" or len(words) == 2):
        up = text.upper()
        return sorted(n for n in param_names if n.startswith(up))
    if key in FILE_ARGS:
        if cmd == "plot" and len(words) >= 2:
            return []  # fields: free text
        return _files(text)
    return []


class StatusBar:
    """The top terminal row, redrawn twice a second from a thread, inside save/restore cursor."""

    def __init__(self, session, stream, interval_s: float = 0.5):
        self.s = session
        self.stream = stream
        self.interval_s = interval_s
        self.lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="gcs-status", daemon=True)
        self.rows = 0

    def start(self) -> None:
        cols, rows = shutil.get_terminal_size((100, 30))
        self.rows = rows
        with self.lock:
            # Keep row 1 for us: scrolling happens in rows 2..N; the cursor goes to the bottom.
            self.stream.write(f"\033[2;{rows}r\033[{rows};1H")
            self.stream.flush()
        self.draw()
        self._thread.start()

    def draw(self) -> None:
        cols, rows = shutil.get_terminal_size((100, 30))
        try:
            snap = self.s.snap()
            link = self.s.link.link_snapshot()
            text = dashboard.status_line(snap, link, cols - 1)
        except Exception as e:  # never let the bar take the shell down
            text = f"status unavailable: {e}"[: cols - 1]
        with self.lock:
            if rows != self.rows:  # the window was resized: set the region again
                self.rows = rows
                self.stream.write(f"\0337\033[2;{rows}r\0338")
            self.stream.write(f"\0337\033[1;1H\033[2K\033[7m{text:<{cols - 1}}\033[0m\0338")
            self.stream.flush()

    def _run(self) -> None:
        while not self._stop.wait(self.interval_s):
            self.draw()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=1.0)
        with self.lock:
            self.stream.write("\0337\033[1;1H\033[2K\0338\033[r")
            self.stream.flush()


class Shell:
    def __init__(self, session, parser, stdin=None, stdout=None):
        self.s = session
        self.parser = parser
        self.stdin = stdin or sys.stdin
        self.stdout = stdout or sys.stdout
        self.interactive = _isatty(self.stdin) and _isatty(self.stdout)
        self._texts_seen = session.link.vehicle.text_count
        self.bar: StatusBar | None = None
        self.last_code = EXIT_OK
        self._said = ""

    # -- readline ------------------------------------------------------------------------
    def _setup_readline(self):
        try:
            import readline
        except ImportError:  # not on every platform: the shell still works, without editing
            return None
        self._rl = readline
        readline.set_completer_delims(" \t\n")
        readline.set_completer(self._complete)
        if "libedit" in (readline.__doc__ or ""):
            readline.parse_and_bind("bind ^I rl_complete")
        else:
            readline.parse_and_bind("tab: complete")
        self._hist = history_path()
        try:
            readline.read_history_file(self._hist)
        except (FileNotFoundError, OSError):
            pass
        readline.set_history_length(1000)
        return readline

    def _save_history(self) -> None:
        rl = getattr(self, "_rl", None)
        if rl is None:
            return
        try:
            os.makedirs(os.path.dirname(self._hist), exist_ok=True)
            rl.write_history_file(self._hist)
        except OSError:
            pass

    def _complete(self, text: str, state: int):
        if state == 0:
            rl = self._rl
            line = rl.get_line_buffer()[: rl.get_begidx()]
            try:
                words = shlex.split(line)
            except ValueError:
                words = line.split()
            names = ()
            if self.s._params is not None:
                names = list(self.s._params.cache)
            self._matches = [m + ("" if m.endswith(("/", "=")) else " ") for m in completions(words, text, names)]
        return self._matches[state] if state < len(self._matches) else None

    # -- loop ----------------------------------------------------------------------------
    def prompt(self) -> str:
        try:
            snap = self.s.snap()
            mode = snap.get("mode", "?")
            arm = "ARMED" if snap.get("armed") else "disarmed"
        except Exception:
            mode, arm = "?", "?"
        return f"gcs {self.s.sysid} {mode} {arm}> "

    def _print_new_texts(self, already_said: str = "") -> None:
        v = self.s.link.vehicle
        with self.s.link.cond:
            n = v.text_count - self._texts_seen
            new = list(v.texts)[-n:] if n > 0 else []
            self._texts_seen = v.text_count
        for t in new:
            if t.text and t.text in already_said:
                continue  # the failed command's message already quoted it
            self.stdout.write(f"[{t.severity_name}] {t.text}\n")
        if new:
            self.stdout.flush()

    def run(self) -> int:
        if self.interactive:
            self._setup_readline()
            self.bar = StatusBar(self.s, self.stdout)
            self.bar.start()
            self.stdout.write(f"gcs shell: vehicle {self.s.sysid} on {self.s.link.url}. "
                              "Tab completes, 'help' lists commands, Ctrl-D or 'quit' leaves.\n")
            self.stdout.flush()
        try:
            while True:
                self._print_new_texts(self._said)
                self._said = ""
                try:
                    line = input(self.prompt()) if self.interactive else self._read_plain()
                except EOFError:
                    if self.interactive:
                        self.stdout.write("\n")
                    break
                except KeyboardInterrupt:
                    self.stdout.write("^C\n")
                    continue
                if line is None:
                    break
                line = line.strip()
                if not line or line.startswith("#"):
                    continue
                if line in ("quit", "exit", "q"):
                    break
                self.last_code = self.execute(line)
        finally:
            if self.bar is not None:
                self.bar.stop()
            self._save_history()
        return EXIT_OK

    def _read_plain(self):
        ln = self.stdin.readline()
        return None if ln == "" else ln

    def execute(self, line: str) -> int:
        if line in ("help", "?"):
            self.stdout.write(self.parser.format_help())
            return EXIT_OK
        try:
            argv = shlex.split(line)
        except ValueError as e:
            self.stdout.write(f"gcs: {e}\n")
            return EXIT_USAGE
        if argv and argv[0] == "help":
            argv = argv[1:] + ["--help"]
        if argv and argv[0] == "shell":
            self.stdout.write("already in the shell\n")
            return EXIT_USAGE
        try:
            a = self.parser.parse_args(argv)
        except UsageError as e:
            self.stdout.write(f"{e}\n")
            return EXIT_USAGE
        except SystemExit:  # --help printed its text
            return EXIT_OK
        out = Output(a.json, a.quiet, stream=self.stdout)
        try:
            code = run_parsed(a, self.s, out)
        except KeyboardInterrupt:
            out.end_progress()
            self.stdout.write("interrupted\n")
            return 130
        self._said = out.last_warning
        if code != EXIT_OK:
            self.stdout.write(f"[exit {code}]\n")
        self.stdout.flush()
        return code


def _isatty(f) -> bool:
    try:
        return f.isatty()
    except (AttributeError, ValueError):
        return False
