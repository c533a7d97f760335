"""The image checks of `make firmware` (target_tool.py objects and budget): two images must be
linked from the same objects apart from the transport, hash for hash, and each must fit its
flash and RAM budget. Fed with map files written here and objects made here; the archive
member case uses the cross toolchain's ar, as the build does."""

import importlib.util
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[4]
SPEC = importlib.util.spec_from_file_location("target_tool", ROOT / "firmware" / "port" / "cortex-m" / "target_tool.py")
target_tool = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(target_tool)

AR = "arm-none-eabi-ar"


def map_file(path, inputs):
    """A GNU ld map listing one kept .text section per input (one of them wrapped as ld wraps
    long section names), after a discarded-sections part that must not count."""
    lines = ["Discarded input sections", "", " .text.unused   0x00000000   0x4 discarded.o", "",
             "Linker script and memory map", ""]
    for k, name in enumerate(inputs):
        if k == 0:
            lines += [" .text.a_very_long_function_name_that_ld_puts_on_its_own_line",
                      f"                0x08000{k:03x}0       0x10 {name}"]
        else:
            lines.append(f" .text.f{k}      0x08000{k:03x}0       0x10 {name}")
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def objects(tmp_path, names, content=b"obj"):
    out = []
    for n in names:
        p = tmp_path / n
        p.write_bytes(content + n.encode())
        out.append(str(p))
    return out


def run_objects(maps, transports):
    args = target_tool.argparse.Namespace(ar=AR, transport=transports, maps=maps)
    return target_tool.cmd_objects(args)


def test_map_inputs_reads_kept_sections_only(tmp_path):
    a, b = objects(tmp_path, ["main.o", "node.o"])
    inputs = target_tool.map_inputs(map_file(tmp_path / "x.map", [a, b]))
    assert inputs == {a, b}


def test_same_objects_but_the_transport_pass(tmp_path, capsys):
    shared = objects(tmp_path, ["main.o", "node.o", "clock.o"])
    bx = objects(tmp_path, ["can_port_bxcan.o", "bxcan.o"])
    sl = objects(tmp_path, ["can_port_slcan.o", "slcan.o", "usart.o"])
    m1 = map_file(tmp_path / "a.map", shared + bx)
    m2 = map_file(tmp_path / "b.map", sl + shared)
    rc = run_objects([m1, m2], ["can_port_bxcan.o", "bxcan.o", "can_port_slcan.o", "slcan.o", "usart.o"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "3 input objects besides the transport" in out
    digests = [line.split("sha256 ")[1] for line in out.splitlines() if "sha256" in line]
    assert len(digests) == 2 and digests[0] == digests[1]


def test_an_object_in_one_image_only_fails(tmp_path, capsys):
    shared = objects(tmp_path, ["main.o", "node.o"])
    (tmp_path / "other").mkdir()
    node_copy = objects(tmp_path / "other", ["node.o"])  # compiled twice: another file
    m1 = map_file(tmp_path / "a.map", shared)
    m2 = map_file(tmp_path / "b.map", [shared[0]] + node_copy)
    assert run_objects([m1, m2], ["bxcan.o"]) == 1
    assert "is linked into only one" in capsys.readouterr().err


def test_an_object_not_named_as_transport_counts(tmp_path, capsys):
    shared = objects(tmp_path, ["main.o"])
    extra = objects(tmp_path, ["usart.o"])
    m1 = map_file(tmp_path / "a.map", shared)
    m2 = map_file(tmp_path / "b.map", shared + extra)
    assert run_objects([m1, m2], ["bxcan.o"]) == 1
    assert run_objects([m1, m2], ["usart.o"]) == 0


def test_archive_members_are_hashed_by_content(tmp_path):
    one, two = objects(tmp_path, ["fx.o", "kin.o"])
    lib = tmp_path / "libcore.a"
    subprocess.run([AR, "rcs", str(lib), one, two], check=True)
    h_fx = target_tool.input_hash(AR, f"{lib}(fx.o)")
    h_kin = target_tool.input_hash(AR, f"{lib}(kin.o)")
    assert h_fx == target_tool.input_hash(AR, one) and h_kin == target_tool.input_hash(AR, two)
    assert h_fx != h_kin


def test_budget(monkeypatch, capsys):
    sections = {"small.elf": {".isr_vector": 392, ".text": 20000, ".ARM.exidx": 8, ".data": 100, ".stack": 2048,
                              ".bss": 3000, ".noinit": 8},
                "big.elf": {".isr_vector": 392, ".text": 40000, ".stack": 2048, ".bss": 7000}}
    monkeypatch.setattr(target_tool, "size_sections", lambda tool, elf: sections[elf])
    args = target_tool.argparse.Namespace(size="size", flash=32768, ram=8192, elfs=["small.elf"])
    assert target_tool.cmd_budget(args) == 0
    # flash 392 + 20000 + 8 + 100, RAM 2048 + 100 + 3000 + 8
    assert "flash 20500 B" in capsys.readouterr().out
    assert target_tool.image_use("size", "small.elf") == (20500, 5156)
    args.elfs = ["small.elf", "big.elf"]
    assert target_tool.cmd_budget(args) == 1
    err = capsys.readouterr().err
    assert "big.elf: flash 40392 B > 32768 B" in err and "big.elf: RAM 9048 B > 8192 B" in err
