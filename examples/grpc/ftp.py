#!/usr/bin/env python3
"""Files on the vehicle over MAVLink FTP (mavsdk-grpc binding): list, upload, compare, rename, download, remove.

    python examples/native/ftp.py [URL]   # default udpin://0.0.0.0:14540

Lists the SD card (/fs/microsd), uploads a file, checks it with the vehicle's CRC32, renames
it, downloads it back with burst reads, removes it, and downloads every parameter at once
as `@PARAM/param.pck`. Exits 0 on success, 1 on failure.
"""

import asyncio
import os
import struct
import sys
import tempfile

from free_port_server import connected_system

URL = sys.argv[1] if len(sys.argv) > 1 else "udpin://0.0.0.0:14540"
SD = "/fs/microsd"
TIMEOUT_S = 90.0


async def run() -> None:
    print(f"waiting for a vehicle on {URL} ...", flush=True)
    async with connected_system(URL) as drone:
        ftp = drone.ftp
        listing = await ftp.list_directory(SD)
        print(f"{SD}: " + ", ".join(e.name for e in listing.entries), flush=True)

        work = tempfile.mkdtemp()
        local = os.path.join(work, "hello.txt")
        data = os.urandom(5000) + b"hello, vehicle\n"
        with open(local, "wb") as f:
            f.write(data)
        async for _ in ftp.upload(local, SD):
            pass
        print(f"uploaded {len(data)} bytes to {SD}/hello.txt", flush=True)
        if not await ftp.are_files_identical(local, f"{SD}/hello.txt"):
            raise RuntimeError("the vehicle's CRC32 differs from the local file's")
        print("CRC32 on the vehicle matches", flush=True)
        await ftp.rename(f"{SD}/hello.txt", f"{SD}/renamed.txt")
        back = os.path.join(work, "back")
        os.makedirs(back)  # a burst download writes into an existing folder
        async for _ in ftp.download(f"{SD}/renamed.txt", back, True):
            pass
        with open(os.path.join(back, "renamed.txt"), "rb") as f:
            if f.read() != data:
                raise RuntimeError("the downloaded file differs")
        print("renamed and downloaded back intact (burst read)", flush=True)
        await ftp.remove_file(f"{SD}/renamed.txt")
        names = [e.name for e in (await ftp.list_directory(SD)).entries]
        if "renamed.txt" in names:
            raise RuntimeError("remove_file left the file")
        print("removed", flush=True)

        async for _ in ftp.download("@PARAM/param.pck", work, True):
            pass
        with open(os.path.join(work, "param.pck"), "rb") as f:
            magic, count, total = struct.unpack("<HHH", f.read(6))
        if magic != 0x671B or count != total or count < 50:
            raise RuntimeError(f"param.pck header {magic:#x} {count} {total}")
        print(f"@PARAM/param.pck: {count} parameters in one download", flush=True)


def main() -> int:
    try:
        asyncio.run(asyncio.wait_for(run(), TIMEOUT_S))
    except Exception as e:  # noqa: BLE001 - an example reports any failure and exits non-zero
        print(f"FAILED: {type(e).__name__}: {e}", flush=True)
        return 1
    print("OK", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
