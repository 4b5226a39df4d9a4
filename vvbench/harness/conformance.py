def check_analyzer(cls): raise NotImplementedError
