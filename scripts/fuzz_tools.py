#!/usr/bin/env python3
"""Mutation fuzzing of the command-line tools (what a held-out file or a typo can do to them).

    python3 scripts/fuzz_tools.py BIN_DIR [--iterations N] [--seed S] [--only NAME] [--data DIR]

Builds valid inputs for every tool (simulated beacon / flange / arena frames, an ASCII PCD and,
when ../shared/data is there, excerpts of the Intel log and relations, OptiOdom ticks, the lgfloor
map and scans, VLP-16 packets, the bag fixtures of tests/bag/data, also through the data tools' --bag), then runs each tool N times on a mutated copy: structural edits
(deleted, duplicated, truncated, shuffled lines, flipped bytes, PCD header fields, NaN / inf /
1e38 floats in binary data) and numeric extremes (a number of a file or of the command line
replaced by 1e20, 1e300, 1e-300, nan, inf, 2^31, 2^64, ...). A run fails when the tool dies on a
signal, hangs (60 s), exits with a code outside its documented set (0, 1, 2; odometry_calibrate
also 3) or prints a sanitizer report or an assertion. Build BIN_DIR with
`LIDARLOC_SANITIZE=1 scripts/test.sh build-san` (ASan + UBSan; BIN_DIR = build-san/bin) so that
out-of-range conversions and memory errors are caught too, not only crashes. Failing inputs are kept under the work folder; exit
code 1 when any run failed. 2026-12-13: 15 targets × 100 structural + 23 × 60 numeric mutations
on the ASan+UBSan build found two undefined conversions (brick_detect, relocalize), since fixed
(core/grid_index.hpp); none left.
"""
import argparse
import json
import math
import os
import random
import re
import shutil
import struct
import subprocess
import sys
import tempfile

EXTREMES = ['1e20', '-1e20', '1e300', '-1e300', '1e-300', '0', '-0', '1e38', '3.5e38', '-3.5e38', '2147483648',
            '-2147483649', '9.3e18', '-9.3e18', 'nan', 'inf', '-inf', '1e-45', '4294967295', '18446744073709551616',
            '1e5', '-1']
TOKENS = EXTREMES + ['', 'abc', '0x10', '3.5.5', '"', '{', '[', ']', '}', ',', ':']
NUMBER = re.compile(rb'(?<![A-Za-z_])-?\d+\.?\d*(?:[eE][-+]?\d+)?')


def run(cmd, timeout=120):
    return subprocess.run(cmd, shell=True, capture_output=True, timeout=timeout)


def make_seeds(bin_dir, data, d):
    """Valid inputs in folder d; returns the targets (name, command with {f}, seed file or None, kind)."""
    b = bin_dir
    run(f'{b}/simulate_beacon --seed 3 --count 1 --out {d}/sb')
    run(f'{b}/simulate_flange --seed 3 --count 1 --out {d}/sf')
    run(f'{b}/simulate_arena --seed 3 --frames 1 --out {d}/sa')
    rng = random.Random(1)
    with open(f'{d}/ascii.pcd', 'w') as f:
        pts = [(4.0, -0.3 + 0.01 * k, -0.1 + 0.05 * r, 150.0 if (k < 12 or 40 <= k < 52) else 20.0)
               for k in range(60) for r in range(4)]
        pts += [(rng.uniform(1, 8), rng.uniform(-5, 5), rng.uniform(-1, 1), rng.uniform(0, 100)) for _ in range(200)]
        f.write('# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n'
                f'WIDTH {len(pts)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(pts)}\nDATA ascii\n')
        for p in pts:
            f.write('%.4f %.4f %.4f %.1f\n' % p)
    t = [
        ('beacon_pcd', 'beacon_locate {f}', f'{d}/sb/frame_0000.pcd', 'pcd'),
        ('beacon_ascii', 'beacon_locate {f}', f'{d}/ascii.pcd', 'numeric'),
        ('flange_calib', f'flange_locate --calib {{f}} --cloud {d}/sf/frame_0000.pcd --circles {d}/sf/frame_0000.circles.json',
         f'{d}/sf/calib.yaml', 'text'),
        ('flange_circles', f'flange_locate --calib {d}/sf/calib.yaml --cloud {d}/sf/frame_0000.pcd --circles {{f}}',
         f'{d}/sf/frame_0000.circles.json', 'text'),
        ('flange_pcd', f'flange_locate --calib {d}/sf/calib.yaml --cloud {{f}} --circles {d}/sf/frame_0000.circles.json',
         f'{d}/sf/frame_0000.pcd', 'pcd'),
        ('brick_poses', f'brick_detect --poses {{f}} {d}/sa/frame_0000.pcd', f'{d}/sa/POSES.txt', 'text'),
        ('cli_beacon', f'beacon_locate --stripe-width 0.168 --stripe-height 0.419 --gap 0.629 --min-intensity 101 '
         f'--range-accuracy 0.03 {d}/sb/frame_0000.pcd', None, 'cli'),
        ('cli_brick', f'brick_detect --poses {d}/sa/POSES.txt --arena -30,30,-20,20 --sensor-height 0.45 '
         f'{d}/sa/frame_0000.pcd', None, 'cli'),
    ]
    intel = f'{data}/intel-lab/intel.clf'
    if os.path.exists(intel):
        with open(intel) as src, open(f'{d}/intel.clf', 'w') as dst:
            dst.writelines(line for _, line in zip(range(400), src))
        with open(f'{data}/intel-lab/intel.relations') as src, open(f'{d}/rel.txt', 'w') as dst:
            dst.writelines(line for _, line in zip(range(60), src))
        with open(f'{d}/traj.txt', 'wb') as f:
            f.write(run(f'{b}/scan_match --log {d}/intel.clf --quiet').stdout)
        t += [
            ('scan_match', 'scan_match --log {f} --quiet', f'{d}/intel.clf', 'text'),
            ('scan_match_numeric', 'scan_match --log {f} --quiet', f'{d}/intel.clf', 'numeric'),
            ('slam_eval_rel', f'slam_eval --relations {{f}} --trajectory {d}/traj.txt', f'{d}/rel.txt', 'text'),
            ('slam_eval_traj', f'slam_eval --relations {d}/rel.txt --trajectory {{f}}', f'{d}/traj.txt', 'text'),
            ('cli_scan_match', f'scan_match --log {d}/intel.clf --quiet --max-iterations 40 --max-correspondence-dist 0.4 '
             '--max-angular-correction-deg 45 --max-linear-correction 0.5 --epsilon-xy 1e-6 --outliers-max-perc 0.9 '
             '--keyframe-distance 0.1 --keyframe-angle-deg 10 --local-map-keyframes 5 --map-radius 5 --max-range 50',
             None, 'cli'),
        ]
    run1 = f'{data}/optiodom-diff/diff/circular/231220200157/231220200157_run-01.csv'
    if os.path.exists(run1):
        rows = [line.strip().split(',') for line in open(run1) if line.strip()][:300]
        with open(f'{d}/ticks.txt', 'w') as tk, open(f'{d}/truth.txt', 'w') as tr:
            tk.write('# t,left,right\n')
            tr.write('t x y yaw\n')
            for r in rows:
                tk.write(f'{r[0]},{r[5]},{r[4]}\n')
                tr.write(f'{r[0]} {r[1]} {r[2]} {r[3]}\n')
        odo = ' --ticks-per-rev 2796.8 --wheel-diameter 0.084 --wheelbase 0.2 --increments'
        t += [
            ('odo_replay', 'odometry_replay --ticks {f}' + odo, f'{d}/ticks.txt', 'text'),
            ('odo_cal_ticks', f'odometry_calibrate --ticks {{f}} --truth {d}/truth.txt' + odo, f'{d}/ticks.txt', 'text'),
            ('odo_cal_truth', f'odometry_calibrate --ticks {d}/ticks.txt --truth {{f}}' + odo, f'{d}/truth.txt', 'text'),
            ('cli_odo_cal', f'odometry_calibrate --ticks {d}/ticks.txt --truth {d}/truth.txt' + odo, None, 'cli'),
        ]
    lg = f'{data}/socspioneer-lgfloor'
    if os.path.exists(f'{lg}/scans.jsonl'):
        with open(f'{lg}/lgfloor.yaml') as src, open(f'{d}/lgfloor.yaml', 'w') as dst:
            for line in src:
                dst.write(f'image: {lg}/lgfloor.pgm\n' if line.startswith('image:') else line)
        with open(f'{lg}/scans.jsonl') as src, open(f'{d}/req.jsonl', 'w') as dst:
            for i, line in zip(range(5), src):
                req = {'scan': json.loads(line)}
                if i > 2:
                    req['history'] = [[10.7, 12.7, 0.67]]
                dst.write(json.dumps(req) + '\n')
        reloc = f'relocalize --map {d}/lgfloor.yaml --laser-pose 0.135,0,0 --track --no-global'
        t += [
            ('reloc_req', reloc + ' --requests {f}', f'{d}/req.jsonl', 'text'),
            ('reloc_req_numeric', reloc + ' --requests {f}', f'{d}/req.jsonl', 'numeric'),
            ('reloc_yaml', f'relocalize --map {{f}} --requests {d}/req.jsonl --no-global', f'{d}/lgfloor.yaml', 'text'),
        ]
    packets = f'{data}/nebula-vlp16/vlp16_packets.bin'
    if os.path.exists(packets):
        with open(packets, 'rb') as src, open(f'{d}/packets.bin', 'wb') as dst:
            dst.write(src.read(1206 * 100))
        t += [('lidar_check', 'lidar_check --packets {f}', f'{d}/packets.bin', 'bin'),
              ('cli_lidar_check', f'lidar_check --packets {d}/packets.bin --expected-hz 10 --rate-tolerance 0.05', None, 'cli')]
    bags = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'tests', 'bag', 'data')
    if os.path.exists(f'{bags}/ros1_lz4.bag'):
        t += [('bag_info_ros1', 'bag_info {f}', f'{bags}/ros1_lz4.bag', 'bin'),
              ('bag_info_mcap', 'bag_info {f}', f'{bags}/mcap_ros2_zstd.mcap', 'bin'),
              ('bag_info_sqlite', 'bag_info {f}', f'{bags}/ros2_humble.db3', 'bin'),
              ('bag_export_scan', f'bag_export {{f}} --topic /scan --out {d}/bag_out', f'{bags}/ros1_none.bag', 'bin'),
              ('bag_export_cloud', f'bag_export {{f}} --topic /cloud --out {d}/bag_out', f'{bags}/mcap_ros2_unchunked.mcap', 'bin'),
              ('bag_export_tf', f'bag_export {{f}} --topic /tf --out {d}/bag_out --frames odom,base_link',
               f'{bags}/ros1_bz2.bag', 'bin'),
              # the data tools on --bag
              ('lidar_check_bag', 'lidar_check --bag {f} --topic /velodyne', f'{bags}/ros1_lz4.bag', 'bin'),
              ('beacon_bag_cloud', 'beacon_locate --bag {f} --topic /cloud', f'{bags}/mcap_ros2_lz4.mcap', 'bin'),
              ('beacon_bag_velodyne', 'beacon_locate --bag {f} --topic /velodyne', f'{bags}/ros2_humble.db3', 'bin'),
              ('brick_bag', 'brick_detect --bag {f} --topic /cloud', f'{bags}/ros1_none.bag', 'bin'),
              ('scan_match_bag', 'scan_match --quiet --bag {f} --topic /scan', f'{bags}/mcap_ros1.mcap', 'bin')]
        if os.path.exists(f'{d}/lgfloor.yaml'):
            t += [('reloc_bag', f'relocalize --map {d}/lgfloor.yaml --track --no-global --bag {{f}} --topic /scan',
                   f'{bags}/ros1_bz2.bag', 'bin')]
    return t


def mutate_text(b, r):
    if not b:
        return b'x'
    lines = b.split(b'\n')
    i = r.randrange(len(lines))
    k = r.randrange(8)
    if k == 0 and len(lines) > 1:
        del lines[i]
    elif k == 1:
        toks = lines[i].replace(b',', b' , ').split(b' ')
        toks[r.randrange(len(toks))] = r.choice(TOKENS).encode()
        lines[i] = b' '.join(toks).replace(b' , ', b',')
    elif k == 2:
        return b[:r.randrange(len(b) + 1)]
    elif k == 3:
        lines.insert(i, lines[i] * r.randrange(1, 4))
    elif k == 4:
        bb = bytearray(b)
        for _ in range(r.randrange(1, 8)):
            bb[r.randrange(len(bb))] = r.randrange(256)
        return bytes(bb)
    elif k == 5:
        lines[i] = lines[i][:r.randrange(len(lines[i]) + 1)]
    elif k == 6:
        r.shuffle(lines)
    else:
        lines[i] = b''.join(r.choice([b'1', b'-', b'.', b'e', b' ', b',', b'9', b'nan']) for _ in range(r.randrange(1, 40)))
    return b'\n'.join(lines)


def mutate_numeric(b, r):
    spots = list(NUMBER.finditer(b))
    if not spots:
        return mutate_text(b, r)
    bb = bytearray(b)
    for m in sorted(r.sample(spots, min(len(spots), r.randrange(1, 4))), key=lambda m: -m.start()):
        bb[m.start():m.end()] = r.choice(EXTREMES).encode()
    return bytes(bb)


def mutate_pcd(b, r):
    if not b:
        return b'x'
    h = b.find(b'DATA')
    h = b.find(b'\n', h) + 1 if h >= 0 else 0
    k = r.randrange(5)
    if k == 0:
        return mutate_numeric(b[:h], r) + b[h:]
    if k == 1:
        return mutate_text(b[:h], r) + b[h:]
    if k == 2:
        return b[:r.randrange(len(b) + 1)]
    bb = bytearray(b)
    if k == 3 and len(bb) > h + 4:
        for _ in range(r.randrange(1, 200)):
            p = r.randrange(h, len(bb) - 4)
            p -= (p - h) % 4
            bb[p:p + 4] = struct.pack('<f', r.choice([math.nan, math.inf, -math.inf, 1e38, -1e38, 0.0, 255.0, 1e-45]))
        return bytes(bb)
    for _ in range(r.randrange(1, 64)):
        bb[r.randrange(len(bb))] = r.randrange(256)
    return bytes(bb)


def mutate_bin(b, r):
    if not b:
        return b'x'
    k = r.randrange(3)
    if k == 1:
        return b[:r.randrange(len(b) + 1)]
    if k == 2:
        return b + bytes(r.randrange(256) for _ in range(r.randrange(1, 3000)))
    bb = bytearray(b)
    for _ in range(r.randrange(1, 100)):
        bb[r.randrange(len(bb))] = r.randrange(256)
    return bytes(bb)


MUTATORS = {'text': mutate_text, 'numeric': mutate_numeric, 'pcd': mutate_pcd, 'bin': mutate_bin, 'cli': mutate_numeric}


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('bin_dir')
    ap.add_argument('--iterations', type=int, default=50)
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--only', default=None)
    ap.add_argument('--data', default=os.environ.get('LIDARLOC_DATA_DIR', os.path.join(here, '..', '..', 'shared', 'data')))
    ap.add_argument('--work', default=None, help='work folder (default: a new temporary one)')
    a = ap.parse_args()
    bin_dir = os.path.abspath(a.bin_dir)
    work = a.work or tempfile.mkdtemp(prefix='lidarloc_fuzz_')
    os.makedirs(f'{work}/seeds', exist_ok=True)
    targets = make_seeds(bin_dir, os.path.abspath(a.data), f'{work}/seeds')
    env = dict(os.environ, ASAN_OPTIONS='detect_leaks=0', UBSAN_OPTIONS='print_stacktrace=1')
    failures = 0
    for name, cmd, seed, kind in targets:
        if a.only and a.only != name:
            continue
        if seed and not os.path.exists(seed):
            print(f'{name}: skipped (no seed input: {seed})')
            continue
        r = random.Random(f'{name}/{a.seed}')
        base = open(seed, 'rb').read() if seed else cmd.encode()
        ext = os.path.splitext(seed)[1] if seed else ''
        bad = 0
        for it in range(a.iterations):
            m = MUTATORS[kind](base, r)
            for _ in range(r.randrange(0, 3)):
                m = MUTATORS[kind](m, r)
            if seed:
                path = f'{work}/{name}{ext}'
                with open(path, 'wb') as f:
                    f.write(m)
                full = f'{bin_dir}/' + cmd.format(f=path)
            else:
                path, full = None, f'{bin_dir}/' + m.decode(errors='replace')
            try:
                p = subprocess.run(full, shell=True, capture_output=True, timeout=60, env=env)
                rc, err = p.returncode, p.stderr.decode(errors='replace')
            except subprocess.TimeoutExpired:
                rc, err = 'timeout', ''
            allowed = (0, 1, 2, 3) if name.startswith(('odo_cal', 'cli_odo_cal')) else (0, 1, 2)
            if (rc == 'timeout' or rc not in allowed or 'Sanitizer' in err or 'runtime error' in err
                    or 'Assert' in err or 'terminate called' in err):
                bad += 1
                keep = f'{work}/fail_{name}_{it}{ext}'
                if path:
                    shutil.copy(path, keep)
                else:
                    with open(keep, 'w') as f:
                        f.write(full + '\n')
                print(f'FAIL {name} #{it}: exit {rc}, input kept as {keep}\n  {err[-400:].strip()}')
        failures += bad
        print(f'{name}: {a.iterations} runs, {bad} failed', flush=True)
    print(f'{failures} failed runs (work folder {work})')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
