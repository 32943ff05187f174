"""ltlabs.robots"""
