def write_report(*a, **k):
    raise NotImplementedError
