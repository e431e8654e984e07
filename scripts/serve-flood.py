#!/usr/bin/env python3
"""How long `scarab serve --tcp` takes to read through 1 MiB sent without a
frame delimiter (then a 0 and the end of the stream): the time from the first
byte to the server's "client left", which it says once it has taken every
byte. Other clients wait that long.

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
