"""The JSON files a run writes are strict JSON: a quantity that could not be measured (a NaN
front speed, an infinite ratio) is null, which every JSON reader accepts."""

import json
import math

import numpy as np

from wavewarp.outputs.run_dir import json_bytes


def test_not_a_number_is_written_as_null():
    doc = {"speed": math.nan, "ratios": [1.5, math.inf, -math.inf], "nested": {"x": np.float32("nan")},
           "count": np.int64(3), "kept": np.float64(0.25), "name": "t-maze"}
    text = json_bytes(doc).decode()
    assert "NaN" not in text and "Infinity" not in text
    back = json.loads(text)
    assert back == {"speed": None, "ratios": [1.5, None, None], "nested": {"x": None}, "count": 3, "kept": 0.25,
                    "name": "t-maze"}
