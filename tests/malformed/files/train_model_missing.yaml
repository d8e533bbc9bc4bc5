model: no_such_model.yaml
