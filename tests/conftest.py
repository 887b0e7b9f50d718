pytest_plugins = ["pytester", "tests.skip_summary"]
