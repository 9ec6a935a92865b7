#!/usr/bin/python3
"""tools/check_layers.py on a tiny fixture tree: it passes a tree that keeps to its layers and
fails each kind of include that goes against them (run by ctest as code.layers_selftest)."""

import os
import subprocess
import sys
import tempfile
import unittest

CHECKER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools",
                       "check_layers.py")
CMAKE = "cavg_layer(low yaml-cpp)\ncavg_layer(mid cavg_low)\ncavg_layer(high cavg_mid)\n"
FILES = {
    "CMakeLists.txt": CMAKE,
    "include/cavg/low/low.hpp": "#pragma once\n#include <vector>\n",
    "src/low/low.cpp": '#include "cavg/low/low.hpp"\n#include "low/detail.hpp"\n',
    "src/low/detail.hpp": "#pragma once\n",
    "include/cavg/mid/mid.hpp": '#pragma once\n#include "cavg/low/low.hpp"\n',
    "src/mid/mid.cpp": '#include "cavg/mid/mid.hpp"\n#include "part.hpp"\n',
    "src/mid/part.hpp": "#pragma once\n",
    "include/cavg/high/high.hpp": '#pragma once\n#include "cavg/mid/mid.hpp"\n',
    "src/high/high.cpp": '#include "cavg/high/high.hpp"\n#include "cavg/low/low.hpp"\n',
    "tests/low/low_test.cpp": '#include "cavg/low/low.hpp"\n#include "low/detail.hpp"\n',
    "tests/support/util.hpp": '#include "cavg/high/high.hpp"\n',
    "python/module.cpp": '#include "cavg/high/high.hpp"\n#include "cavg/low/low.hpp"\n',
}


class CheckLayersTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.root = self.tmp.name
        for rel, text in FILES.items():
            self.write(rel, text)

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, rel, text):
        path = os.path.join(self.root, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write(text)

    def check(self):
        p = subprocess.run([sys.executable, CHECKER, "--root", self.root], capture_output=True,
                           text=True)
        return p.returncode, p.stdout

    def assert_fails(self, *needles):
        rc, out = self.check()
        self.assertEqual(rc, 1, out)
        for n in needles:
            self.assertIn(n, out)

    def test_a_tree_that_keeps_to_its_layers_passes(self):
        rc, out = self.check()
        self.assertEqual(rc, 0, out)

    def test_an_upward_include_of_a_source_fails(self):
        self.write("src/low/low.cpp", '#include "cavg/low/low.hpp"\n#include "cavg/mid/mid.hpp"\n')
        self.assert_fails('src/low/low.cpp:2: #include "cavg/mid/mid.hpp"', "low includes mid")

    def test_an_upward_include_of_a_public_header_fails(self):
        self.write("include/cavg/mid/mid.hpp", '#pragma once\n#include <cavg/high/high.hpp>\n')
        self.assert_fails("include/cavg/mid/mid.hpp:2:", "mid includes high")

    def test_an_upward_include_by_a_relative_path_fails(self):
        self.write("include/cavg/low/low.hpp", '#pragma once\n#include "../mid/mid.hpp"\n')
        self.assert_fails("low includes mid")

    def test_a_private_header_of_another_layer_fails(self):
        self.write("src/high/high.cpp", '#include "mid/part.hpp"\n')
        self.assert_fails("a private header of mid")

    def test_a_public_header_including_a_private_one_fails(self):
        self.write("include/cavg/low/low.hpp", '#pragma once\n#include "low/detail.hpp"\n')
        self.assert_fails("a public header includes a private one")

    def test_a_layers_tests_keep_to_the_layer(self):
        self.write("tests/low/low_test.cpp", '#include "cavg/high/high.hpp"\n')
        self.assert_fails("tests/low/low_test.cpp:1:", "low includes high")

    def test_a_layers_other_test_folder_is_the_layers(self):
        self.write("tests/low_extra/x_test.cpp", '#include "low/detail.hpp"\n')
        self.assertEqual(self.check()[0], 0)
        self.write("tests/low_extra/x_test.cpp", '#include "cavg/mid/mid.hpp"\n')
        self.assert_fails("tests/low_extra/x_test.cpp:1:", "low includes mid")

    def test_the_top_sees_no_private_header(self):
        self.write("python/module.cpp", '#include "mid/part.hpp"\n')
        self.assert_fails("python/module.cpp:1:", "the private header of mid")

    def test_an_undeclared_folder_and_dependency_fail(self):
        self.write("src/extra/x.cpp", "\n")
        self.write("CMakeLists.txt", CMAKE + "cavg_layer(top cavg_nowhere)\n")
        self.assert_fails("src/extra: not a layer", "cavg_nowhere is not a layer declared above")


if __name__ == "__main__":
    unittest.main()
