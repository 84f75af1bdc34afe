#!/usr/bin/python3
"""The viewer's server under abuse (loopback only; every loop is bounded and stops by itself).

Usage: test_server_abuse.py RSV FIXTURES SHARED [plain|sanitized]

Starts `rsv serve` on a small dataset and, twice over, throws at it: 200 concurrent
connections, slow clients that stall mid-header (closed after --timeout), headers and bodies
over the limits, invalid UTF-8 and JSON, and views racing with their own render
cancellation from 8 threads. Then checks that it still answers, that its memory did not grow
from the first round to the second (plain build only: the sanitizers' allocators keep freed
memory in quarantine, and LeakSanitizer checks leaks there instead), that a server bound off
loopback refuses the API without its token, and that it stops cleanly on SIGINT.
"""
import json
import os
import random
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

from rsvtest import RSV, check, finish, tmpdir

PLAIN = len(sys.argv) < 5 or sys.argv[4] == "plain"
WORK = tmpdir()
TIMEOUT = 2  # the server's --timeout (seconds)


def make_data():
    path = os.path.join(WORK, "abuse.txt")
    rng = random.Random(5)
    with open(path, "w") as f:
        f.write("qx qy qz intensity\n")
        for i in range(20 ** 3):
            x, y, z = i % 20, i // 20 % 20, i // 400
            r2 = (x - 10) ** 2 + (y - 10) ** 2 + (z - 10) ** 2
            f.write(f"{1 + 0.001 * x + 1e-5 * rng.random():.7f} {0.001 * y:.6f} {0.001 * z:.6f} "
                    f"{1 + 1e4 * 2.718 ** (-r2 / 20):.3f}\n")
    return path


def start(data, host="127.0.0.1", extra=()):
    p = subprocess.Popen([RSV, "serve", data, "--host", host, "--port", "0", "--timeout", str(TIMEOUT),
                          "--threshold", "0", "--radius", "0.0015", "--size", "48x48", "--threads", "2", *extra],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    m = re.search(r"http://[^:]+:(\d+)/(\?token=(\w+))?", line)
    if not m:
        p.kill()
        sys.exit("rsv serve did not print its address: %r %s" % (line, p.stderr.read()))
    p.stdout.readline()
    return p, int(m.group(1)), m.group(3)


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        return int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))


def request(port, method, path, body=None, headers=None, timeout=30):
    """One request on its own connection; returns (status, headers, body bytes)."""
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    try:
        h = {"Host": "127.0.0.1", "Connection": "close"}
        if method == "POST":
            h["Content-Type"] = "application/json"
        if body is not None:
            h["Content-Length"] = str(len(body))
        h.update(headers or {})
        head = f"{method} {path} HTTP/1.1\r\n" + "".join(f"{k}: {v}\r\n" for k, v in h.items()) + "\r\n"
        s.sendall(head.encode() + (body or b""))
        return read_response(s)
    finally:
        s.close()


def read_response(s):
    data = b""
    while True:
        try:
            chunk = s.recv(65536)
        except (ConnectionResetError, socket.timeout):
            break
        if not chunk:
            break
        data += chunk
    if not data:
        return None, {}, b""
    head, _, body = data.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    status = int(lines[0].split()[1])
    hdrs = {k.lower(): v.strip() for k, _, v in (l.partition(":") for l in lines[1:])}
    return status, hdrs, body


def json_error(status, body, want, what):
    """An error answer: the status, valid UTF-8 JSON with an 'error' message."""
    check(status == want, f"{what}: status {status}, expected {want}")
    try:
        msg = json.loads(body.decode("utf-8"))["error"]
        check(isinstance(msg, str) and msg, f"{what}: empty error message")
    except (UnicodeDecodeError, ValueError, KeyError) as e:
        check(False, f"{what}: not a UTF-8 JSON error ({e}): {body[:120]!r}")


def many_connections(port, n=200):
    """n connections open at once, each with a request in flight, all answered."""
    socks = [socket.create_connection(("127.0.0.1", port), timeout=60) for _ in range(n)]
    for s in socks:
        s.sendall(b"GET /api/info HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
    ok = 0
    for s in socks:
        status, _, body = read_response(s)
        ok += status == 200 and b'"samples":8000' in body
        s.close()
    check(ok == n, f"{n} concurrent connections: {ok} answered 200")


def slow_clients(port, n=20):
    """Clients that stop mid-header are closed by the server after its timeout, while it
    goes on answering everyone else."""
    socks = []
    for _ in range(n):
        s = socket.create_connection(("127.0.0.1", port), timeout=TIMEOUT + 8)
        s.sendall(b"GET /api/info HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
        socks.append(s)
    status, _, _ = request(port, "GET", "/api/info")
    check(status == 200, f"answers while {n} clients stall: {status}")
    t0 = time.monotonic()
    closed = 0
    for s in socks:
        try:
            closed += s.recv(100) == b""
        except (ConnectionResetError, socket.timeout):
            closed += 1
        s.close()
    took = time.monotonic() - t0
    check(closed == n and took < TIMEOUT + 8, f"slow clients: {closed}/{n} closed in {took:.1f} s")


def dribblers(port, n=260):
    """Clients that send a header byte every half second (so the idle timeout never fires)
    are cut off at the header deadline (min(--timeout, 10) s from the connection's start),
    and valid requests are answered again soon after, although the dribblers took every slot."""
    socks = []
    for _ in range(n):
        try:
            s = socket.create_connection(("127.0.0.1", port), timeout=5)
            s.sendall(b"GET /api/info HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Drip: ")
            socks.append(s)
        except OSError:
            break
    t0 = time.monotonic()
    answered = None
    while time.monotonic() - t0 < TIMEOUT + 8:
        for s in socks:
            try:
                s.send(b"a")
            except OSError:
                pass
        try:
            status, _, _ = request(port, "GET", "/api/info", timeout=2)
        except OSError:
            status = None
        if status == 200 and answered is None:
            answered = time.monotonic() - t0
        time.sleep(0.5)
        if answered is not None:
            break
    cut = 0
    for s in socks:
        s.settimeout(0.2)
        try:
            s.send(b"a")
            cut += s.recv(100) == b""
        except (OSError, socket.timeout):
            cut += 1
        s.close()
    check(answered is not None and answered < TIMEOUT + 4,
          f"{len(socks)} dribbling clients: a valid request answered after {answered} s")
    check(cut >= len(socks) - 1, f"dribbling clients cut off at the header deadline: {cut} of {len(socks)}")
    print(f"dribblers: {len(socks)} connections, a valid request answered after {answered:.1f} s, "
          f"{cut} cut off", flush=True)


def names_and_origins(port):
    """A loopback server answers only its own names and its own page: DNS rebinding (another
    Host) and cross-site requests (another Origin, a text/plain POST) are refused; so is a
    URL with %00."""
    status, _, body = request(port, "GET", "/api/info", headers={"Host": "attacker.example"})
    json_error(status, body, 403, "Host attacker.example")
    check(b"Host" in body, f"the refusal names the Host: {body[:200]}")
    status, _, body = request(port, "GET", "/api/info", headers={"Host": f"localhost:{port}"})
    check(status == 200, f"Host localhost:{port}: {status}")
    status, _, body = request(port, "GET", "/api/info", headers={"Host": "localhost:9000"})
    check(status == 200, f"Host localhost:9000 (an SSH tunnel's port): {status}")
    status, _, body = request(port, "GET", "/api/info", headers={"Host": "127.0.0.1.attacker.example"})
    json_error(status, body, 403, "Host 127.0.0.1.attacker.example")
    status, _, body = request(port, "POST", "/api/view", body=b'{"session":"x"}',
                              headers={"Origin": "http://evil.example", "Host": f"127.0.0.1:{port}"})
    json_error(status, body, 403, "Origin evil.example")
    status, _, body = request(port, "POST", "/api/view", body=b'{"session":"x"}',
                              headers={"Content-Type": "text/plain"})
    json_error(status, body, 415, "a text/plain POST")
    status, _, _ = request(port, "GET", "/api/info", headers={"Origin": f"http://127.0.0.1:{port}"})
    check(status == 200, f"our own Origin: {status}")
    status, _, body = request(port, "GET", "/app.js%00.png")
    check(status == 404, f"/app.js%00.png: {status} (not app.js)")
    status, _, _ = request(port, "GET", "/app.js")
    check(status == 200, f"/app.js: {status}")


def oversized(port):
    # headers over libmicrohttpd's 64 KiB connection memory: refused (4xx) or cut off
    status, _, _ = request(port, "GET", "/api/info", headers={"X-Big": "a" * 100000})
    check(status is None or 400 <= status < 500, f"100 kB header: status {status}")
    # a declared body over the 1 MiB limit: 400 (issue #5) before it is sent
    s = socket.create_connection(("127.0.0.1", port), timeout=30)
    # (headers only: body bytes the server never reads would turn its close into a reset)
    s.sendall(b"POST /api/view HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: 50000000\r\n\r\n")
    status, _, body = read_response(s)
    s.close()
    json_error(status, body, 400, "50 MB declared body")
    # a chunked body (no length) that grows over the limit
    s = socket.create_connection(("127.0.0.1", port), timeout=30)
    s.sendall(b"POST /api/view HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\nConnection: close\r\n\r\n")
    chunk = b"%x\r\n%s\r\n" % (65536, b" " * 65536)
    try:
        for _ in range(24):
            s.sendall(chunk)
        s.sendall(b"0\r\n\r\n")
    except (BrokenPipeError, ConnectionResetError):
        pass
    status, _, body = read_response(s)
    s.close()
    check(status in (400, None), f"1.5 MiB chunked body: status {status}")


def bad_bodies(port):
    cases = [(b'{"session":"s","eye":[1,2', "truncated JSON"),
             (b"\xff\xfe\x00garbage", "binary body"),
             (b'{"session":"\xc3\x28\xff","eye":[1,0,0],"forward":[1,0,0]}', "invalid UTF-8 session"),
             (b'{"session":"u","eye":[1,0,0],"forward":[1,0,0],"mode":"\xe2\x82"}', "invalid UTF-8 mode"),
             (b"[" * 5000 + b"]" * 5000, "deep nesting"),
             (b'{"session":"u","eye":[1e999,0,0],"forward":[1,0,0]}', "infinite number")]
    for body, what in cases:
        status, _, resp = request(port, "POST", "/api/view", body)
        json_error(status, resp, 400, what)
    status, _, resp = request(port, "POST", "/api/settings/parse",
                              b'{"config":"DEFAULT_FOLDER=/d\xff\\nRESOLUTON\xe2=5\\n"}')
    json_error(status, resp, 400, "bad config text")
    status, _, resp = request(port, "GET", "/api/no/such/\xff")
    json_error(status, resp, 404, "unknown API path")


def final_frame(port, sess, seq, tries=120):
    level = -1
    for _ in range(tries):
        status, hdrs, _ = request(port, "GET", f"/api/frame?session={sess}&seq={seq}&level={level}")
        if status == 200 and hdrs.get("x-rsv-final") == "1" and hdrs.get("x-rsv-seq") == str(seq):
            return True
        if status == 200 and hdrs.get("x-rsv-seq") == str(seq):
            level = int(hdrs.get("x-rsv-level", level))
    return False


def memory_budget(data):
    """Views are admitted by memory: with --max-memory 16 (MiB) and 16 sessions asking for
    1024x1024 views at once (10 MiB of images each), the images never hold more than the
    budget (GET /api/info's memory.peak), and every view's final frame still arrives."""
    p, port, _ = start(data, extra=["--max-memory", "16"])
    try:
        results = {}

        def one(k):
            view = {"session": f"mem{k}", "eye": [1.01, -0.03, 0.01 + 0.001 * k], "forward": [-0.5, 1, 0.3],
                    "width": 1024, "height": 1024}
            status, _, body = request(port, "POST", "/api/view", json.dumps(view).encode())
            results[k] = status == 200 and final_frame(port, f"mem{k}", json.loads(body)["seq"])

        ts = [threading.Thread(target=one, args=(k,)) for k in range(16)]
        t0 = time.monotonic()
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        took = time.monotonic() - t0
        mem = {}
        for _ in range(100):  # (a render gives its images back just after its final frame is out)
            status, _, body = request(port, "GET", "/api/info")
            mem = json.loads(body)["memory"] if status == 200 else {}
            if mem.get("used") == 0:
                break
            time.sleep(0.1)
        check(sum(results.values()) == 16, f"memory budget: {sum(results.values())} of 16 final frames arrived")
        check(mem.get("budget") == 16 << 20 and 10 << 20 <= mem.get("peak", 0) <= 16 << 20 and mem.get("used") == 0,
              f"memory budget: the images' peak {mem.get('peak')} within the budget {mem.get('budget')}, "
              f"{mem.get('used')} held after")
        print(f"memory budget: 16 views of 1024x1024 in {took:.1f} s, images' peak {mem.get('peak', 0) / 2**20:.1f} MiB "
              f"(budget 16 MiB; 160 MiB without it)", flush=True)
    finally:
        p.send_signal(signal.SIGINT)
        p.wait(timeout=60)


def racing_views(port, threads=8, rounds=12):
    """Views of one shared session from many threads, each cancelling the render before it:
    every answer is 200/204, and the last view's final frame always arrives."""
    bad = []

    def worker(k):
        rng = random.Random(k)
        for i in range(rounds):
            sess = "race" if i % 3 else f"own{k}"
            view = {"session": sess, "eye": [1.01 + 0.05 * rng.random(), -0.03, 0.01 + 0.02 * rng.random()],
                    "forward": [-0.5, 1, 0.3], "width": 24 + 8 * (i % 3), "height": 24,
                    "mode": rng.choice(["dvr", "mip", "sum"])}
            status, _, body = request(port, "POST", "/api/view", json.dumps(view).encode())
            if status != 200:
                bad.append(("view", status, body[:100]))
                continue
            seq = json.loads(body)["seq"]
            status, _, _ = request(port, "GET", f"/api/frame?session={sess}&seq={seq}&level=-1")
            if status not in (200, 204):
                bad.append(("frame", status))

    ts = [threading.Thread(target=worker, args=(k,)) for k in range(threads)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    check(not bad, f"racing views: unexpected answers {bad[:5]}")
    view = {"session": "race", "eye": [1.0, -0.03, 0.02], "forward": [0.2, 1, 0.1], "width": 32, "height": 32}
    status, _, body = request(port, "POST", "/api/view", json.dumps(view).encode())
    seq = json.loads(body)["seq"] if status == 200 else 0
    final = False
    level = -1  # each poll waits for a level newer than the last one seen (a long poll)
    for _ in range(60):
        status, hdrs, _ = request(port, "GET", f"/api/frame?session=race&seq={seq}&level={level}")
        if status == 200 and hdrs.get("x-rsv-final") == "1" and hdrs.get("x-rsv-seq") == str(seq):
            final = True
            break
        if status == 200 and hdrs.get("x-rsv-seq") == str(seq):
            level = int(hdrs.get("x-rsv-level", level))
    check(final, "the last view's final frame arrives after the race")


def token_required(data):
    p, port, token = start(data, host="0.0.0.0")
    try:
        check(token is not None and len(token) == 32, f"off-loopback server prints a token: {token}")
        status, _, body = request(port, "GET", "/api/info")
        json_error(status, body, 403, "no token")
        status, _, body = request(port, "GET", "/api/info", headers={"X-RSV-Token": "0" * 32})
        json_error(status, body, 403, "wrong token")
        status, _, _ = request(port, "GET", f"/api/info?token={token}")
        check(status == 200, f"token in the query: {status}")
        status, _, _ = request(port, "GET", "/api/info", headers={"X-RSV-Token": token})
        check(status == 200, f"token in the header: {status}")
        # off loopback one address holds at most 64 connections: the 65th is closed at once
        held = []
        for _ in range(64):
            c = socket.create_connection(("127.0.0.1", port), timeout=5)
            c.sendall(b"GET /api/info HTTP/1.1\r\nHost: x\r\n")
            held.append(c)
        time.sleep(0.3)
        extra = socket.create_connection(("127.0.0.1", port), timeout=5)
        try:
            extra.sendall(b"GET /api/info?token=" + token.encode() + b" HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
            got = extra.recv(100)
        except (ConnectionResetError, BrokenPipeError, socket.timeout):
            got = b""
        extra.close()
        check(got == b"", f"a 65th connection from one address is refused: {got[:40]!r}")
        for c in held:
            c.close()
        time.sleep(0.3)
        status, _, _ = request(port, "GET", "/api/info", headers={"X-RSV-Token": token})
        check(status == 200, f"answered again once they are closed: {status}")
    finally:
        p.send_signal(signal.SIGINT)
        p.wait(timeout=30)


def main():
    data = make_data()
    memory_budget(data)
    p, port, _ = start(data)
    try:
        racing_views(port, threads=2, rounds=3)  # warm up: fields built, sessions made
        warm = rss_kib(p.pid)
        after = []
        for round_no in range(2):
            t0 = time.monotonic()
            many_connections(port)
            slow_clients(port)
            dribblers(port)
            names_and_origins(port)
            oversized(port)
            bad_bodies(port)
            racing_views(port)
            after.append(rss_kib(p.pid))
            print(f"round {round_no + 1}: {time.monotonic() - t0:.1f} s, RSS {after[-1] / 1024:.1f} MiB "
                  f"(warm {warm / 1024:.1f} MiB)", flush=True)
        status, _, _ = request(port, "GET", "/api/info")
        check(status == 200 and p.poll() is None, "still answers after the abuse")
        if PLAIN:
            check(after[1] - after[0] <= 16 * 1024,
                  f"no growth from round 1 to round 2: {after[0]} -> {after[1]} KiB")
            check(after[1] - warm <= 96 * 1024, f"within 96 MiB of the warm server: {warm} -> {after[1]} KiB")
    finally:
        p.send_signal(signal.SIGINT)
        try:
            rc = p.wait(timeout=60)
        except subprocess.TimeoutExpired:
            p.kill()
            rc = "hung"
        err = p.stderr.read()
    check(rc == 0, f"stops cleanly on SIGINT: exit {rc}; stderr tail: {err[-2000:]}")
    token_required(data)
    shutil.rmtree(WORK, ignore_errors=True)
    finish("server_abuse")


main()
