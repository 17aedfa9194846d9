// placeholder until the channel validation is written
