"""What the population benches share: a throwaway PostgreSQL cluster, the
CPU seconds of a process, and a release `serve` started on a database."""
import glob, http.client, os, shutil, subprocess, tempfile, time

from population import free_port

ROOT = os.geteuid() == 0


def cpu_seconds(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def as_postgres(argv):
    return ["setpriv", "--reuid=postgres", "--regid=postgres", "--init-groups"] + argv if ROOT else argv


class Postgres:
    """A throwaway cluster: initdb, pg_ctl start with fsync on."""

    def __init__(self):
        bins = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=lambda p: int(p.split("/")[4]))
        if not bins:
            raise SystemExit("PostgreSQL is needed: apt-get install -y postgresql")
        self.bin = os.path.dirname(bins[-1])
        self.version = self.bin.split("/")[4]
        self.dir = tempfile.mkdtemp(prefix="scale-pg-")
        if ROOT:
            shutil.chown(self.dir, "postgres", "postgres")
        subprocess.run(as_postgres([f"{self.bin}/initdb", "-D", f"{self.dir}/data", "-A", "trust", "-U", "postgres",
                                    "-E", "UTF8", "--no-sync"]), check=True, capture_output=True)
        self.port = free_port()
        options = f"-p {self.port} -k {self.dir} -c listen_addresses=127.0.0.1 -c fsync=on -c max_connections=400"
        subprocess.run(as_postgres([f"{self.bin}/pg_ctl", "-D", f"{self.dir}/data", "-o", options, "-l",
                                    f"{self.dir}/log", "-w", "-t", "60", "start"]), check=True, capture_output=True)
        with open(f"{self.dir}/data/postmaster.pid") as f:
            self.postmaster = int(f.readline())
        self.databases = 0

    def sql(self, database, query):
        out = subprocess.run([f"{self.bin}/psql", "-h", "127.0.0.1", "-p", str(self.port), "-U", "postgres",
                              "-d", database, "-tAc", query], check=True, capture_output=True, text=True).stdout
        return out.strip()

    def fresh_database(self):
        self.databases += 1
        name = f"scale_{self.databases}"
        self.sql("postgres", f"CREATE DATABASE {name}")
        return name

    def cpu(self):
        """CPU seconds of the postmaster and its children (the backends)."""
        total = cpu_seconds(self.postmaster)
        for stat in glob.glob("/proc/[0-9]*/stat"):
            try:
                with open(stat) as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == self.postmaster:
                total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        return total

    def stop(self):
        subprocess.run(as_postgres([f"{self.bin}/pg_ctl", "-D", f"{self.dir}/data", "-m", "immediate", "stop"]),
                       capture_output=True)
        shutil.rmtree(self.dir, ignore_errors=True)


def start_server(binary, log, database, port):
    """A release `serve` on `database` at `port`, logging to `log`, once ready."""
    server = subprocess.Popen(
        [binary, "serve", "--addr", f"127.0.0.1:{port}", "--database", database, "--max-sessions", "10000000"],
        stdout=open(log, "w"), stderr=subprocess.STDOUT)
    for _ in range(600):
        if server.poll() is not None:
            raise RuntimeError(f"serve exited: {open(log).read()[-2000:]}")
        try:
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=1)
            c.request("GET", "/readyz")
            if c.getresponse().status == 200:
                return server
        except OSError:
            pass
        time.sleep(0.05)
    raise RuntimeError("the server did not start")
