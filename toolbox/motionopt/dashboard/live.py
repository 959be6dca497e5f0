"""The dashboard live: served over gRPC (or the rerun web viewer) by the `rerun` CLI bound to an
explicit address, or sent to a running viewer or proxy."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path

from ..core.errors import UserError
from .comparison import Comparison, new_recording


def parse_address(addr: str | None, default_host: str = "127.0.0.1", default_port: int = 9876):
    """(host, port) from 'host', 'host:port', ':port', 'port' or '[v6]:port'."""
    if not addr:
        return default_host, default_port
    addr = addr.strip()
    if addr.startswith("["):
        host, _, rest = addr[1:].partition("]")
        port = rest.lstrip(":") or str(default_port)
    elif addr.count(":") == 1:
        host, port = addr.split(":")
    elif addr.isdigit():
        host, port = default_host, addr
    else:
        host, port = addr, str(default_port)
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise UserError(f"bad address '{addr}': port must be a number in 1..65535")
    return host or default_host, int(port)


def grpc_url(addr: str | None) -> str:
    """A rerun gRPC proxy URL from a URL, 'host:port' or a port (default 127.0.0.1:9876)."""
    if addr and "://" in addr:
        return addr
    host, port = parse_address(addr)
    host = f"[{host}]" if ":" in host else host
    return f"rerun+http://{host}:{port}/proxy"


def _wait_for_port(host: str, port: int, proc, timeout: float = 15.0) -> None:
    connect_host = "127.0.0.1" if host in ("0.0.0.0", "") else ("::1" if host == "::" else host)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise UserError(f"the rerun server exited at start (code {proc.returncode}); "
                            f"is {host}:{port} already in use?")
        try:
            with socket.create_connection((connect_host, port), timeout=0.5):
                return
        except OSError:
            time.sleep(0.1)
    raise UserError(f"the rerun server did not listen on {host}:{port} within {timeout:.0f} s")


def rerun_cli() -> str:
    """Path of the `rerun` binary shipped with rerun-sdk (RERUN_CLI_PATH overrides it)."""
    import os
    import shutil

    if os.environ.get("RERUN_CLI_PATH"):
        return os.environ["RERUN_CLI_PATH"]
    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).parent / ("rerun.exe" if sys.platform.startswith("win")
                                                 else "rerun")
        if exe.is_file():
            return str(exe)
    except ImportError:
        pass
    found = shutil.which("rerun")
    if not found:
        raise UserError("the rerun command-line tool is not installed (pip install rerun-sdk)")
    return found


def web_viewer_url(host: str, web_port: int, grpc: str) -> str:
    """The address a browser opens: the web viewer, told which gRPC proxy to read."""
    from urllib.parse import quote

    host = f"[{host}]" if ":" in host else host
    return f"http://{host}:{web_port}/?url={quote(grpc, safe='')}"


def serve_dashboard(cases, robot, bind: str | None = None, summaries=None, *,
                    with_robot: bool = True, wait: bool = True, web_port: int | None = None):
    """Serve the comparison over gRPC on `bind` (default 127.0.0.1:9876) until interrupted;
    with `web_port`, also the rerun web viewer over HTTP on that port of the same host.

    The SDK's own `serve_grpc` (and `serve_web_viewer`) listen on every interface, so the server is
    the `rerun` CLI (`--serve-grpc`, or `--serve-web` for the web viewer too) started with an
    explicit `--bind`; this process sends the data to it and the server keeps it for viewers that
    connect later. Returns (process, url) when `wait` is False: the web viewer's URL with
    `web_port`, else the gRPC URL.
    """
    host, port = parse_address(bind)
    if web_port is not None and (not 0 < int(web_port) < 65536 or int(web_port) == port):
        raise UserError(f"web port {web_port} must be in 1..65535 and differ from the gRPC port {port}",
                        field="web_port")
    comp = Comparison(cases, robot, summaries, with_robot=with_robot)
    import signal

    proc = _start_server(host, port, web_port)

    def _stop(signum, frame):  # SIGTERM ends the server like Ctrl-C does
        raise KeyboardInterrupt

    # SIGINT too: a process started in the background of a script inherits SIGINT ignored, and
    # Python then never raises KeyboardInterrupt, so "until Ctrl-C" would be forever
    stops = (signal.SIGTERM, signal.SIGINT) if wait else ()
    previous = {sig: signal.signal(sig, _stop) for sig in stops}
    try:
        _wait_for_port(host, port, proc)
        if web_port is not None:
            _wait_for_port(host, int(web_port), proc)
        connect_host = "127.0.0.1" if host == "0.0.0.0" else ("::1" if host == "::" else host)
        url = grpc_url(f"[{connect_host}]:{port}" if ":" in connect_host else f"{connect_host}:{port}")
        rec = new_recording(comp.name)
        rec.connect_grpc(url, default_blueprint=comp.blueprint)
        comp.record(rec)
        rec.flush(timeout_sec=60.0)
        rec.disconnect()
        if web_port is not None:
            url = web_viewer_url(connect_host, int(web_port), url)
        if not wait:
            return proc, url
        if web_port is not None:
            print(f"web viewer on {host}:{web_port}, data on {host}:{port}; open in a browser: {url}  "
                  "(Ctrl-C to stop)", flush=True)
        else:
            print(f"serving on {host}:{port}; view with: rerun {url}  (Ctrl-C to stop)", flush=True)
        proc.wait()
    except BaseException:
        stop_server(proc)
        raise
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return proc, url


def _start_server(host: str, port: int, web_port: int | None):
    """The `rerun` CLI serving gRPC on host:port (and the web viewer on `web_port`), started."""
    import os

    if web_port is None:
        cmd = [rerun_cli(), "--serve-grpc", "--bind", host, "--port", str(port)]
    else:
        cmd = [rerun_cli(), "--serve-web", "--bind", host, "--port", str(port),
               "--web-viewer-port", str(int(web_port))]
    # rerun's start-up lines print a second URL (with "localhost"): only warnings, unless asked
    env = {**os.environ, "RUST_LOG": os.environ.get("RUST_LOG", "warn")}
    return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=env)


def stop_server(proc) -> None:
    """End a server started by `serve_dashboard` (this process's own child, by its handle)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def connect_dashboard(cases, robot, addr: str | None = None, summaries=None, *,
                      with_robot: bool = True, timeout: float = 30.0) -> str:
    """Send the comparison to a running viewer or proxy (default rerun+http://127.0.0.1:9876/proxy)."""
    from urllib.parse import urlsplit

    url = grpc_url(addr)
    parts = urlsplit(url)
    if parts.hostname:  # fail fast: the SDK would otherwise buffer and retry for a long time
        default = 443 if parts.scheme.endswith("https") else 9876
        try:
            with socket.create_connection((parts.hostname, parts.port or default), timeout=3.0):
                pass
        except OSError as exc:
            raise UserError(f"no rerun viewer or server is listening at {url} ({exc.strerror or exc}); "
                            "start one with `rerun` or use --save") from None
    comp = Comparison(cases, robot, summaries, with_robot=with_robot)
    rec = new_recording(comp.name)
    rec.connect_grpc(url, default_blueprint=comp.blueprint)
    comp.record(rec)
    try:
        rec.flush(timeout_sec=timeout)
    except Exception as exc:  # rerun raises its own error types on a flush timeout
        raise UserError(f"could not send to the viewer at {url} ({exc})") from None
    finally:
        rec.disconnect()
    return url
