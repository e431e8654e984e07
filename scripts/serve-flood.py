#!/usr/bin/env python3
"""How long `scarab serve --tcp` takes to read through 1 MiB sent without a
frame delimiter (then a 0 and the end of the stream): the time from the first
byte to the server's "client left", which it says once it has taken every
byte. Other clients wait that long. Then a client that trickles a byte a
second and 40 consoles after it, each a ping: how many are answered.

    scripts/serve-flood.py [SCARAB]
"""
import socket, subprocess, sys, time, threading
binary = sys.argv[1] if len(sys.argv) > 1 else "target/release/scarab"
p = subprocess.Popen([binary, "serve", "--tcp", "127.0.0.1:0"], stderr=subprocess.PIPE, text=True)
addr = None
for line in p.stderr:
    if "listening on" in line:
        addr = line.split("listening on ")[1].strip(); break
host, port = addr.rsplit(":", 1)
events = []
def rd():
    for line in p.stderr:
        events.append((time.time(), line.strip()))
threading.Thread(target=rd, daemon=True).start()
s = socket.create_connection((host, int(port)))
time.sleep(0.3)
t0 = time.time()
s.sendall(b"\x42" * (1 << 20) + b"\x00")
s.shutdown(socket.SHUT_WR)
while not any("left" in e[1] for e in events) and time.time() - t0 < 60:
    time.sleep(0.01)
left = [e[0] for e in events if "left" in e[1]]
print(f"{binary}: 1 MiB without a delimiter read through in {(left[0] - t0) if left else float('nan'):.2f} s")
p.kill()


def trickle(binary, clients=40):
    """A client that trickles a byte a second (never a frame's end), then
    `clients` consoles one after the other, each a ping: how many are answered."""
    p = subprocess.Popen([binary, "serve", "--tcp", "127.0.0.1:0"], stderr=subprocess.PIPE, text=True)
    for line in p.stderr:
        if "listening on" in line:
            addr = line.split("listening on ")[1].strip()
            break
    threading.Thread(target=lambda: p.stderr.read(), daemon=True).start()
    host, port = addr.rsplit(":", 1)
    s = socket.create_connection((host, int(port)))
    stop = []

    def drip():
        while not stop:
            try:
                s.sendall(b"\x55")
            except OSError:
                return
            time.sleep(1.0)
    threading.Thread(target=drip, daemon=True).start()
    time.sleep(4.0)
    answered = 0
    for _ in range(clients):
        c = subprocess.run([binary, "console", "--tcp", addr, "--script", "-"], input="ping\n",
                           capture_output=True, text=True, timeout=60)
        answered += c.returncode == 0
    stop.append(1)
    p.kill()
    print(f"{binary}: with a client trickling a byte a second, {answered} of {clients} others answered")


trickle(binary)
