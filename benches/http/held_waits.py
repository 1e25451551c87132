"""2,000 held waits on one serve process: CPU and memory while they wait,
and how fast an answer wakes them all."""
import asyncio, json, os, subprocess, sys, tempfile, time, urllib.request

binary, n = sys.argv[1], int(sys.argv[2])
work = tempfile.mkdtemp()
port = 18555
server = subprocess.Popen([binary, "serve", "--addr", f"127.0.0.1:{port}", "--database", f"{work}/s.db"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
base = f"http://127.0.0.1:{port}"
for _ in range(100):
    try:
        urllib.request.urlopen(base + "/readyz"); break
    except Exception:
        time.sleep(0.1)

def cpu_and_rss():
    with open(f"/proc/{server.pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    ticks = int(fields[11]) + int(fields[12])
    with open(f"/proc/{server.pid}/status") as f:
        rss = next(int(l.split()[1]) for l in f if l.startswith("VmRSS"))
    return ticks / os.sysconf("SC_CLK_TCK"), rss

root = os.path.join(os.path.dirname(binary), "../../examples/museum")
body = json.dumps({"robot": json.load(open(f"{root}/robot.json")), "humans": json.load(open(f"{root}/humans.json"))}).encode()
req = urllib.request.Request(base + "/v1/sessions", data=body, headers={"content-type": "application/json"})
sid = json.load(urllib.request.urlopen(req))["id"]
q = json.load(urllib.request.urlopen(f"{base}/v1/sessions/{sid}/query?wait=25"))
resp = urllib.request.urlopen(f"{base}/v1/sessions/{sid}")
tag = resp.headers["etag"]

async def held(results):
    r, w = await asyncio.open_connection("127.0.0.1", port)
    w.write(f"GET /v1/sessions/{sid}?wait=25 HTTP/1.1\r\nhost: x\r\nif-none-match: {tag}\r\nconnection: close\r\n\r\n".encode())
    await w.drain()
    line = await r.readline()
    results.append((time.monotonic(), line.split()[1].decode()))
    await r.read()
    w.close()

async def main():
    results = []
    _, rss_idle = cpu_and_rss()
    tasks = [asyncio.create_task(held(results)) for _ in range(n)]
    await asyncio.sleep(3)  # all connected and held
    cpu0, rss0 = cpu_and_rss()
    await asyncio.sleep(10)
    cpu1, rss1 = cpu_and_rss()
    answered = time.monotonic()
    data = json.dumps({"state": q["state"], "is_subgoal": True}).encode()
    await asyncio.to_thread(urllib.request.urlopen, urllib.request.Request(
        f"{base}/v1/sessions/{sid}/answers", data=data, headers={"content-type": "application/json"}))
    await asyncio.gather(*tasks)
    last = max(t for t, _ in results)
    statuses = {s for _, s in results}
    print(json.dumps({"held": n, "cpu_s_during_10s_hold": round(cpu1 - cpu0, 3),
                      "rss_kib_idle": rss_idle, "rss_kib_while_held": rss1, "rss_kib_growth_in_hold": rss1 - rss0,
                      "all_answered_ms_after_answer": round((last - answered) * 1000, 1),
                      "statuses": sorted(statuses)}))

asyncio.run(main())
server.terminate()
