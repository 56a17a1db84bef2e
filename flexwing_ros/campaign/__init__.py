"""Campaigns: studies that run the tunnel graph or many analyses.

A campaign sits above the graph (:mod:`flexwing_ros.tunnel_graph`) and the analyses
(:mod:`flexwing_ros.analysis`), and below the commands (:mod:`flexwing_ros.commands`), which give
them their command lines. Each campaign computes its results as data and renders its report and
figures from that data only.
"""
