# appliance: the on-device core (core/ is added first by the top level)
